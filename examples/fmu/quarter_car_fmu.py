"""A quarter car as another lab would bring it: an FMI 2.0 co-simulation FMU made with PythonFMU,
written without any of the Cam Drum project's code (build it: docs/cosim.md).

SPEC §5's two masses on a point tire, x up from static equilibrium, travel u = x2 − x1:

    m1·x1'' = k1·(x2 − x1) + c1·(x2' − x1')
    m2·x2'' = −k1·(x2 − x1) − c1·(x2' − x1') + k2·(w − x2) + c2·(w' − x2')

with c1 the compression or rebound damping by the sign of u'. The road height w [m] is the one
input (held over a step, its rate from the last two inputs); the outputs are the travel u [m],
the tire's dynamic force [N] and the damper oil temperature [K]: a lumped oil mass heated by the
damper's power c1·u'² and cooled towards the air. Classic RK4 at 0.1 ms inside each step.
Parameters: the SPEC §6 quarter car (drive_sim/plant/examples/quarter_car.yaml).
"""
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment

M1, M2, K1, C_COMP, C_REB, K2, C2 = 15.0, 2.5, 30000.0, 900.0, 1800.0, 120000.0, 60.0
OIL_J_PER_K, OIL_AIR_W_PER_K, AIR_K = 400.0, 1.5, 295.15
H = 1e-4


class QuarterCar(Fmi2Slave):
    author = "a suspension lab"
    description = "SPEC quarter car on a point tire, road height in, travel and damper temperature out"
    default_experiment = DefaultExperiment(start_time=0.0, step_size=0.005)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.road_height = 0.0
        self.travel = self.tire_force = 0.0
        self.damper_temperature = AIR_K
        self.oil_J_per_K = OIL_J_PER_K
        self.x = [0.0, 0.0, 0.0, 0.0]          # x1, v1, x2, v2
        self.w_last = 0.0
        self.register_variable(Real("road_height", start=0.0, causality=Fmi2Causality.input))
        for name, start in (("travel", 0.0), ("tire_force", 0.0), ("damper_temperature", AIR_K)):
            self.register_variable(Real(name, start=start, causality=Fmi2Causality.output,
                                        initial=Fmi2Initial.exact))
        self.register_variable(Real("oil_J_per_K", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def _derivative(self, x, w, dw):
        x1, v1, x2, v2 = x
        du = v2 - v1
        c1 = C_COMP if du > 0 else C_REB
        f_susp = K1 * (x2 - x1) + c1 * du
        f_tire = K2 * (w - x2) + C2 * (dw - v2)
        return [v1, f_susp / M1, v2, (f_tire - f_susp) / M2], c1 * du * du

    def do_step(self, current_time, step_size):
        w = self.road_height
        dw = (w - self.w_last) / step_size if step_size > 0 else 0.0
        self.w_last = w
        n = max(1, round(step_size / H))
        h = step_size / n
        heat = 0.0
        x = self.x
        for _ in range(n):
            k1, p1 = self._derivative(x, w, dw)
            k2, p2 = self._derivative([a + 0.5 * h * b for a, b in zip(x, k1)], w, dw)
            k3, p3 = self._derivative([a + 0.5 * h * b for a, b in zip(x, k2)], w, dw)
            k4, p4 = self._derivative([a + h * b for a, b in zip(x, k3)], w, dw)
            x = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
            heat += h / 6 * (p1 + 2 * p2 + 2 * p3 + p4)
        self.x = x
        self.travel = x[2] - x[0]
        self.tire_force = K2 * (w - x[2]) + C2 * (dw - x[3])
        t = self.damper_temperature
        self.damper_temperature = t + (heat - OIL_AIR_W_PER_K * (t - AIR_K) * step_size) / self.oil_J_per_K
        return True
