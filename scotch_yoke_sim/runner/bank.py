"""A bank of N variants' controllers as a lockstep batch's controller (runner.sweep.run_group)."""

from __future__ import annotations

import numpy as np

from ..controllers import VelocityControllerBank
from ..sim.kernel import ESTIMATES


class GuardedBank:
    """The bank as the kernel's controller: one time for the batch (the simulations step in
    lockstep), and diverged variants fed their own estimate and given no torque, so a runaway
    simulation cannot disturb the others' controllers (or stop the bank). A batch of one
    simulation is stepped with numbers (StepKernel), so its inputs and outputs are numbers."""

    def __init__(self, bank: VelocityControllerBank) -> None:
        self.bank, self.period = bank, bank.period
        self.estimate_names = tuple(getattr(bank, "estimate_names", ESTIMATES))
        self.diverged = np.zeros(bank.n, dtype=bool)
        self._one = bank.n == 1

    @property
    def estimates(self) -> dict[str, np.ndarray | float]:
        est = self.bank.estimates
        return {k: float(est[k][0]) for k in self.estimate_names} if self._one else est

    def update(self, t: np.ndarray | float, phi: np.ndarray | float) -> np.ndarray | float:
        t0 = float(np.max(t))  # a simulation MuJoCo reset has an earlier time; the others share this one
        phi = np.atleast_1d(phi)
        if not self.diverged.any():
            tau = self.bank.update(t0, phi)
        else:
            phi = np.where(self.diverged, self.bank.estimates["phi_hat"], phi)
            tau = np.where(self.diverged, 0.0, self.bank.update(t0, phi))
        return float(tau[0]) if self._one else tau


__all__ = ["GuardedBank"]
