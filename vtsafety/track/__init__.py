"""Flexible slab track: two rails on discrete fasteners over a continuous slab and supporting layer.

Model (paper section 2.2.2, eqs. 23-28; DESIGN 2.2, 2.4)
---------------------------------------------------------
* Each rail is an Euler beam in lateral bending (E I_z), vertical bending (E I_y) and St-Venant
  torsion (G K, rho I_0) on a simply supported segment [0, L], by the Ritz method with the
  modes sin(k pi x / L), k = 1..n_modes (default: half the number of supports).  Amplitudes are
  physical (m, rad) and refer to the shear-centre line.
* N fasteners at x_i = i a, L = (N + 1) a: linear spring-dampers, vertical (two spring lines at
  +-L_r under the foot) and lateral (at the foot, H_ra below the shear centre), coupling lateral
  bending and torsion as in eq. 23.  Eq. 23 as printed has the Y_r terms of its third row with
  the sign opposite to the Psi term of its second row, which makes the fastener stiffness
  non-symmetric; the form used here follows from the fastener's potential energy
  1/2 k_ph (y + H_ra phi - y_s)^2 + 1/2 k_pv (z - z_s)^2 + 1/2 k_pv L_r^2 (phi - phi_s)^2
  and is symmetric.
* CRTS II slab track: the slabs are longitudinally connected, so slab and supporting layer are
  continuous beams (vertical and lateral bending, torsion with a rigid cross-section: the
  "horizontally rigid plate" of the paper) on distributed spring-damper layers (CA mortar,
  subgrade), written in the same sines, integrated by average-acceleration Newmark-beta.
  ``slab_model="rigid"`` puts the fasteners on a rigid foundation instead.

Why every step is O(n_modes) with no transform
----------------------------------------------
On the supports, sin(k pi i / M) (M = N + 1) equals sigma_k sin(r pi i / M) with r the alias
class of k, and the sines r = 1..N are orthogonal over the supports (DST-I):
sum_i sin(r pi i/M) sin(r' pi i/M) = (M/2) delta_rr'.  The rail displacement at the supports is
therefore U_r = sum_{k in r} sigma_k q_k, the fastener force field is diagonal in r, and its
modal force on mode k is sigma_k F_r / a per unit length.  With n_modes <= N every class holds
one mode and the discrete support acts on the modes exactly as its smeared k / a; with
n_modes > N the aliases couple and the discrete-support effects (pinned-pinned resonance,
deflection varying between support and mid-bay) appear.  The slab's modes share the sines, so
rail, fasteners, slab and supporting layer separate into independent small systems per class.

Running distance and the segment
--------------------------------
The segment is long enough for the whole run: L >= 2 end_margin + vehicle_length + run_length;
the front wheel starts at x_start = end_margin + vehicle_length, the rear wheel end_margin from
the start end.  :func:`track_positions` maps the running distance s of the front wheel to the
wheels' track positions x = x_start + s - offset.  The ends are far enough away that the
response at the wheels does not see them (shown in the tests).

Optional moving segment (``TrackParams.window_length > 0``): a segment of fixed length with the
vehicle mid-way; whenever the leading wheelset has advanced ``window_bays`` bays past x_start,
:func:`track_transfer` carries rails, slab and supporting layer (displacement, velocity, the
accelerations the integrators keep) over to the segment shifted forward by those bays, and the
coupled loop lowers the wheels' track positions by the same distance.  The transfer samples
each field on the support lattice (P points per bay when there are more modes than supports),
shifts the samples and projects them back with the discrete sine transform: exact on the
lattice; the track entering at the front is at rest, the stretch leaving at the rear is
dropped.  The cost per step is then independent of the run length.  With the default mode
count (half the supports) the modal series' sharp cut gives every finite segment a small
1/distance tail (an apparent stiffness ripple of period two bays seen by the wheels, its size
set by the distance to the ends); a moving segment of 250 m is as close to a long segment as
the default fixed one (tests/test_track_window_coupled.py).

API (all kernels are numba ``@njit``; they mutate ``st`` in place and return an int status)
------------------------------------------------------------------------------------------
``TrackParams``                         NamedTuple of SI floats with defaults and sources.
``build_track(params) -> TrackModel``    compiled arrays/floats for the kernels.
``new_track_state(track) -> TrackState`` zero state.
``stable_time_step(track, psi=0.5, phi=0.5) -> float``  critical dt of the explicit rail step [s].
``track_positions(track, s_front_wheel, offsets, out)``  out[j] = x_start + s - offsets[j].
``track_static(track, st, x_loads, loads) -> int``  static equilibrium under the wheel loads.
``track_start(track, st, x_loads, loads) -> int``   A_n (= A_{n-1}) for the current state.
``track_predict(track, st, dt, psi, phi) -> int``   Zhai: rail X, V from n to n + 1.
``rail_at(track, st, x, out) -> int``   out float64[2, 6]: rows left/right rail head
                                        [y, z, phi, y_dot, z_dot, phi_dot].
``rails_at(track, st, x_loads, out) -> int``  the same for all wheelsets, out float64[n, 2, 6];
                                        caches the mode shapes for the following track_update.
``track_update(track, st, x_loads, loads, dt) -> int``  foundation to n + 1 (the seam in
                                        track/foundation.py; the slab by Newmark), fastener
                                        forces, rail A_{n+1} (A_n -> A_{n-1}).
``track_transfer(track, st) -> int``    moving segment: shift the state by window_bays bays.
``slab_at``, ``fastener_force_at``, ``track_energy``    diagnostics.

One coupled step (n -> n + 1)::

    track_predict(track, st, dt, psi, phi)      # psi = phi = 0 on the first step
    rails_at(track, st, x_loads, out)           # all wheelsets, after track_positions
    ... contact -> loads[n_wheelsets, 2, 4] ...
    track_update(track, st, x_loads, loads, dt)

Array layouts
-------------
``loads float64[n, 2, 4]``: per wheelset, per rail (0 left, 1 right) [Fy, Fz, Mx, e]: the force of
the wheel ON the rail in the track frame [N] (a wheel pressing down: Fz < 0), the moment about
the rail's shear centre about +x [N m] (eq. 24), the contact's lateral offset [m] (unused; its
lever arm is in Mx).  Rail state ``rail_x[field, rail, mode]``: field 0 lateral y, 1 vertical z,
2 torsion phi; slab state ``slab_u[field, layer, mode]``: layer 0 slab, 1 supporting layer.

Frame and signs: x along the track in the running direction, y LEFT, z UP, roll about +x (a
positive roll lifts the left side).  rail_at returns the top of the head on the rail centre
line: y_head = y_sc - h phi (h = head-to-shear-centre distance), z_head = z_sc; the contact adds
e phi for a contact point at lateral offset e.

Status codes: TRACK_OK 0, TRACK_LOAD_OUTSIDE 1, TRACK_NONFINITE 2, TRACK_SINGULAR 3
(``STATUS_TEXT`` maps them to words).
"""

from vtsafety.track.kernels import (
    STATUS_TEXT,
    TRACK_LOAD_OUTSIDE,
    TRACK_NONFINITE,
    TRACK_OK,
    TRACK_SINGULAR,
    fastener_force_at,
    rail_at,
    rails_at,
    slab_at,
    track_energy,
    track_positions,
    track_predict,
    track_start,
    track_static,
    track_transfer,
    track_update,
)
from vtsafety.track.model import (
    TrackModel,
    TrackState,
    build_track,
    new_track_state,
    stable_time_step,
)
from vtsafety.track.foundation import FOUNDATION_CRTS2, FOUNDATION_RIGID, FOUNDATIONS
from vtsafety.track.params import CONVERGED_MODES_PER_SUPPORT, TrackParams

#: The scenario's track models (track.model): the foundation of the flexible track
#: (:data:`FOUNDATIONS`), or None for rigid rails (no track model; the rails move only with the
#: irregularity).
TRACK_MODELS = {"slab": "crts2", "rails": "rigid", "rigid": None}

__all__ = [
    "FOUNDATIONS", "FOUNDATION_CRTS2", "FOUNDATION_RIGID", "TRACK_MODELS",
    "CONVERGED_MODES_PER_SUPPORT", "TrackParams", "TrackModel", "TrackState", "build_track", "new_track_state",
    "stable_time_step", "track_positions", "track_static", "track_start", "track_predict",
    "rail_at", "rails_at", "track_update", "track_transfer", "slab_at", "fastener_force_at", "track_energy",
    "TRACK_OK", "TRACK_LOAD_OUTSIDE", "TRACK_NONFINITE", "TRACK_SINGULAR", "STATUS_TEXT",
]
