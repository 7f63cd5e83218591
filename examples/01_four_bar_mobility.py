"""Four-bar: the Grubler-Kutzbach count says -2 (spatial), the rank of the loop Jacobian says 1.
Then a full-turn sweep of the crank checked against Freudenstein's closed form."""
import sys

import numpy as np

import linkage as lk
from linkage import mechanisms as M

a, b, c, d = 0.15, 0.45, 0.35, 0.50              # crank, coupler, rocker, ground [m]
model = M.four_bar(a, b, c, d, crank=0.6).compile()
closed = lk.close_loops(model).raise_if_failed()
mob = lk.mobility(model, closed.q)
print(f"spatial count {mob.grubler_spatial}, planar count {mob.grubler_planar}, "
      f"mobility {mob.mobility} ({mob.redundant_constraints} redundant constraint rows)")

cranks = 0.6 + np.linspace(0.0, 2.0 * np.pi, 73)
sweep = lk.sweep(model, "A", cranks)
rocker = -sweep.joints["D"][:, 0]                 # D runs from the rocker to the ground
exact = np.array([M.freudenstein_output(a, b, c, d, th) for th in cranks])
error = np.max(np.abs(np.angle(np.exp(1j * (rocker - exact)))))
print(f"sweep {sweep.status.value}: {sweep.values.size} positions, max |rocker - Freudenstein| = {error:.2e} rad, "
      f"max residual {sweep.residual_norm.max():.1e}")
sys.exit(0 if sweep.completed and error < 1e-9 else 1)
