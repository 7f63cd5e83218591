"""Bennett 4R: an overconstrained spatial loop. The count says -2, yet it moves: a 60-degree
sweep closes at every step with rank-based mobility 1."""
import sys

import numpy as np

import linkage as lk
from linkage import mechanisms as M

model = M.bennett().compile()
th0 = lk.joint_values(model, model.design_q)["R1"][0]
sweep = lk.sweep(model, "R1", th0 + np.radians(np.linspace(0.0, 60.0, 61)))
mobilities = {lk.mobility(model, q).mobility for q in sweep.q[::10]}
print(f"count {lk.mobility(model).grubler_spatial}, mobility along the sweep {sorted(mobilities)}, "
      f"sweep {sweep.status.value}, max residual {sweep.residual_norm.max():.1e}")
sys.exit(0 if sweep.completed and mobilities == {1} else 1)
