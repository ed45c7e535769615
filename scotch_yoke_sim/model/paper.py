"""The paper's published figures, as the reference reports and tests compare with.

Arakelian, Le Baron, Mkrtchyan (2016), example section and Figures 6-9. Nothing in the
simulation reads these: they appear only next to simulated and analytic values. Each is a
`Stated`: a float for comparing, which reports print as the paper writes it ("about 91").
"""


class Stated(float):
    """A value of the paper: a float, with the words the paper states it in (`text`)."""

    text: str

    def __new__(cls, value: float, text: str | None = None) -> "Stated":
        self = super().__new__(cls, value)
        self.text = f"{value:g}" if text is None else text
        return self


CONSTANT_SPEED: dict[str, float] = {
    "torque_amplitude_unbalanced": Stated(24.7),  # N m, "from 24.7 Nm ..."
    "spring_stiffness": Stated(4934.8),  # N/m, "The stiffness coefficient k of each pair of springs is 4934.8N/m"
    "torque_balanced_friction": Stated(0.48),  # N m, "... to 0.48 Nm"
    "F01_balanced": Stated(197.39),  # N, joint O after balancing
    "F21_balanced": Stated(49.35),  # N, joint A after balancing
    "reduction_joint_A": Stated(91.0, "about 91"),  # %, "about 91 % in joint A"
    "reduction_joint_O": Stated(72.0, "about 72"),  # %, "about 72 % in joint O"
    "reduction_input_torque": Stated(98.0),  # %
}

CLOSED_LOOP: dict[str, float] = {
    "disturbance": Stated(-0.48),  # d(t) from t = 4 s
    "t_disturbance": Stated(4.0),  # s
    "speed_recovered_at": Stated(12.0, "about 12"),  # s, "approaches at t = 12 s the constant reference"
    "u_final": Stated(0.48),  # control settles at -d
    "g1": Stated(1.732), "g2": Stated(1.861),  # T_P = 1 s
    "c1": Stated(7.198), "c2": Stated(21.408), "c3": Stated(26.83),  # T_R = 1 s
}
