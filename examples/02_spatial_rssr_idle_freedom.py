"""Spatial RSSR: the count gives 2 and so does the rank, but one of the two is the idle spin of
the coupler about the line of its spherical joints. Velocity analysis from the crank rate."""
import sys

import linkage as lk
from linkage import mechanisms as M

model = M.rssr().compile()
q = lk.close_loops(model).raise_if_failed().q
mob = lk.mobility(model, q)
print(f"count {mob.grubler_spatial}, mobility {mob.mobility}, finite {mob.finite_mobility}, "
      f"idle freedoms {mob.idle_freedoms} {list(mob.idle_bodies)}")
vel = lk.velocity(model, q, {"A": 2.0}).raise_if_failed()     # crank at 2 rad/s
print(f"rocker rate {vel.joint_rates['D'][0]:.6f} rad/s (idle spin left at zero: "
      f"{vel.undetermined} undetermined freedom), |Phi_q v| = {vel.residual:.1e}")
sys.exit(0 if mob.idle_freedoms == 1 and vel.converged else 1)
