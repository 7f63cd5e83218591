"""2D Engin-Moeinzadeh knee: 100 N rectangular pulse of 0.05 s from 55 deg flexion (MDE + RK4),
then the three-body (tibia + patella) kicking run of seed 000 section 3.5 at a coarse step."""
import sys

from knee_models import engin_2d as E
from knee_models import patella_2d as P

r = E.pulse_response(amplitude_N=100.0, duration_s=0.05, t_end_s=0.08, method="mde", integrator="rk4", dt_s=5e-4)
print(f"status {r.status.value}, closure residual {r.max_closure_residual:.2e}, wall {r.wall_time_s:.2f} s")
print(f"peak contact force {r.peak_contact_force_N:.1f} N, max extension {r.max_extension_deg:.2f} deg")
for name, f in r.peak_ligament_force_N.items():
    print(f"  peak {name} force {f:.1f} N")
print(f"joint opened {len(r.open_intervals)} times")
k = P.kick(dt_s=5e-4)
print(f"kick: {k.status.value}, peak tibial angular acceleration {k.peak_tibial_angular_acceleration_rad_s2:.0f} "
      f"rad/s^2 (seed ~360), peak TF {k.peak_tibiofemoral_force_N:.0f} N, PF {k.peak_patellofemoral_force_N:.0f} N")
ok = r.converged and r.max_closure_residual < 1e-8 and k.converged and k.max_closure_residual < 1e-8
sys.exit(0 if ok else 1)
