"""Names of the seven safety indices of the paper (section 3.2, Table 3), shared by every layer.

They are the aggregated channels written by the simulator, the default indices of the density
evolution and the rows of the report's tables.
"""

PAPER_INDICES = (
    "load_reduction_left",  # max wheel load reduction rate dP/P of the left wheels [-]
    "load_reduction_right",
    "derailment_left",  # max derailment coefficient |Q|/P of the left wheels [-]
    "derailment_right",
    "wheelset_lateral_force",  # max |H| over the wheelsets [N]
    "carbody_acc_vertical",  # car-body acceleration at the reference floor point [m/s^2]
    "carbody_acc_lateral",
)

#: Indices evaluated in addition on a curved line (EN 14363's track shift force), and the
#: curve channel kept beside them (the quasi-static cant deficiency of each speed).
CURVE_INDICES = ("track_shift_force",)
CURVE_CHANNELS = ("unbalanced_acceleration",)

__all__ = ["CURVE_CHANNELS", "CURVE_INDICES", "PAPER_INDICES"]
