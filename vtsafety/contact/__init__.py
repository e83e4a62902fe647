"""Wheel-rail contact: profiles, contact search, Hertz normal contact, Kalker + SHE creep.

The coupled solver calls :func:`wheelset_contact` every time step for every wheelset, with a
:class:`ContactModel` built once by :func:`build_contact_model`.  See
:mod:`vtsafety.contact.kernel` for the frames, the state layout and the sign conventions.
"""

from vtsafety.contact.creep import CREEP_FIT, CREEP_KALKER, CREEP_MODELS
from vtsafety.contact.hertz import NORMAL_FIT, NORMAL_HERTZ, NORMAL_MODELS
from vtsafety.contact.kernel import (
    CONTACT_LIFT,
    CONTACT_OK,
    CONTACT_RANGE,
    DIAG_A,
    DIAG_B,
    DIAG_CONFORMAL,
    DIAG_CURV_R,
    DIAG_CURV_W,
    DIAG_DELTA,
    DIAG_F11,
    DIAG_F22,
    DIAG_F23,
    DIAG_F33,
    DIAG_FX,
    DIAG_FY,
    DIAG_GAP,
    DIAG_INCONTACT,
    DIAG_MZ,
    DIAG_N,
    DIAG_NPOINTS,
    DIAG_P,
    DIAG_PEN,
    DIAG_Q,
    DIAG_R,
    DIAG_SECONDARY,
    DIAG_WEIGHT,
    DIAG_X,
    DIAG_XI_SP,
    DIAG_XI_X,
    DIAG_XI_Y,
    DIAG_YR,
    DIAG_YW,
    N_DIAG,
    N_POINT_DIAG,
    V_CREEP_MIN,
    wheelset_contact,
)
from vtsafety.contact.model import (
    GEOMETRY_MODES,
    GEOMETRY_ONLINE,
    GEOMETRY_TABLE,
    ContactModel,
    ContactParams,
    build_contact_model,
)
from vtsafety.contact.static import rigid_contact_position, touch_height

__all__ = [name for name in dir() if name.isupper() or name[0].isupper()] + [
    "build_contact_model",
    "wheelset_contact",
    "touch_height",
    "rigid_contact_position",
]
