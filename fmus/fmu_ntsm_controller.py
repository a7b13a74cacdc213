"""FMU ``NtsmController``: the proposed adaptive integral-NTSM law, eqs. (10)-(20)."""
from teleopmodels.fmi import FmuFace
from teleopmodels.ntsm import AdaptiveState, NtsmGains, ntsm_law
from teleopmodels.sliding import RbfNetwork

_DEFAULT = NtsmGains()


class NtsmController(FmuFace):
    """Sampled controller: evaluates the law at each communication point from the
    inputs as set, holds the torque over the step, and advances its integral term
    and adaptive laws over the step (explicit Euler). Direct feedthrough."""

    FEEDTHROUGH = True
    author = "teleop-cosim"
    description = "Adaptive finite-time integral NTSM controller with RBF compensation (Zhang, Song, Shen)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        k = _DEFAULT
        for name, unit, what in (("lam", "1/s", "lambda, eq. (12)"), ("alpha", "1/s", "alpha, eq. (12)"),
                                 ("beta", "1/s2", "beta, eq. (12)"), ("K1", "N.m.s/rad", "K1, eq. (16)"),
                                 ("K2", None, "K2, eq. (16)")):
            for i in (1, 2):
                self.parameter(f"{name}[{i}]", getattr(k, name)[i - 1], unit, f"{what}, joint {i}")
        self.parameter("r1", k.r1, None, "exponent r1, 1 < r1 < 2")
        self.parameter("r2", k.r2, None, "exponent r2, 0 < r2 < 1")
        self.parameter("sigma", k.sigma, None, "exponent sigma of eq. (16), 0 < sigma < 1")
        self.parameter("Gamma", k.Gamma, None, "adaptation gain of W_hat, eq. (18)")
        self.parameter("xi", k.xi, None, "adaptation gain of omega_hat, eq. (20)")
        self.parameter("mu", k.mu, "rad/s", "dead zone of eq. (20)")
        self.parameter("eta", k.eta, "N.m", "robust gain of eq. (17)")
        self.parameter("s_eps", k.s_eps, "rad/s", "||s|| at or below which the switching term is off")
        for i in range(1, 6):
            self.parameter(f"z_nom[{i}]", k.z_nom[i - 1], None, f"nominal model z{i}")
        self.parameter("g", k.g, "m/s2", "gravity of the nominal model")
        self.parameter("rbf_nodes", 7, None, "number of RBF nodes")
        self.parameter("rbf_c0", -1.5, None, "centre of the first RBF node (every input dimension)")
        self.parameter("rbf_dc", 0.5, None, "spacing of the RBF centres")
        self.parameter("rbf_b", 10.0, None, "RBF width b")
        for name, unit, what in (("q", "rad", "local joint position"), ("dq", "rad/s", "local joint velocity"),
                                 ("qr", "rad", "remote joint position, delayed"),
                                 ("dqr", "rad/s", "remote joint velocity, delayed"),
                                 ("ddqr", "rad/s2", "remote joint acceleration, delayed")):
            for i in (1, 2):
                self.input(f"{name}[{i}]", 0.0, unit, f"{what}, joint {i}")
        self.input("delay", 0.0, "s", "delay d of the remote signal")
        self.input("delay_rate", 0.0, None, "d'")
        self.input("delay_accel", 0.0, "1/s", "d''")
        for name, unit, what in (("tau", "N.m", "control torque"), ("e", "rad", "synchronization error q - qr"),
                                 ("s", "rad/s", "sliding variable, eq. (12)")):
            for i in (1, 2):
                self.output(f"{name}[{i}]", unit, f"{what}, joint {i}")
        self.output("W_norm", None, "Frobenius norm of W_hat")
        self.output("omega_hat", "N.m", "estimated uncertainty bound")
        self._gains = k
        self._state = AdaptiveState()

    def initialize(self) -> None:
        v = self.vector
        self._gains = NtsmGains(
            lam=tuple(v("lam", 2)), alpha=tuple(v("alpha", 2)), beta=tuple(v("beta", 2)), r1=self.r1,
            r2=self.r2, K1=tuple(v("K1", 2)), K2=tuple(v("K2", 2)), sigma=self.sigma, Gamma=self.Gamma,
            mu=self.mu, xi=self.xi, eta=self.eta, s_eps=self.s_eps, z_nom=tuple(v("z_nom", 5)), g=self.g)
        self._net = RbfNetwork(self.rbf_nodes, self.rbf_c0, self.rbf_dc, self.rbf_b)
        self._state = AdaptiveState(W=[[0.0, 0.0] for _ in range(self.rbf_nodes)])
        self._evaluate()

    def _evaluate(self) -> None:
        st = self._state
        out = ntsm_law(self._gains, self._net, (self.q_1, self.q_2), (self.dq_1, self.dq_2),
                       (self.qr_1, self.qr_2), (self.dqr_1, self.dqr_2), (self.ddqr_1, self.ddqr_2),
                       self.delay_rate, self.delay_accel, st.integral, st.W, st.omega)
        self._sample = out
        self.tau_1, self.tau_2 = out.tau
        self.e_1, self.e_2 = out.e
        self.s_1, self.s_2 = out.s
        self.W_norm = st.w_norm()
        self.omega_hat = st.omega

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._state.advance(self._gains, self._sample, step_size)
        self._evaluate()
        return True
