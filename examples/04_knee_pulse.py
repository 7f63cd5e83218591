"""2D Engin-Moeinzadeh knee with the physiological seed-004 ligament set: the drawer test at 25 deg
against normal knees (static), a 100 N rectangular pulse of 0.05 s from 55 deg flexion (MDE + RK4),
then the three-body (tibia + patella) kicking run of seed 000 section 3.5, at coarse steps."""
import sys

from knee_models import engin_2d as E
from knee_models import laxity as L
from knee_models import patella_2d as K
from knee_models import pulse_2d as P

drawer = L.drawer_curve(E.laxity_knee(), 25.0, (0.0, 89.0))
print(f"set-up {E.DEFAULT_SETUP.name}: drawer at 25 deg, 89 N: anterior {1e3 * drawer.translation_at(89.0):.2f} mm, "
      f"posterior {-1e3 * drawer.translation_at(-89.0):.2f} mm (KT-2000 normal knees: 4.4 mm anterior)")
r = P.pulse_response(amplitude_N=100.0, duration_s=0.05, t_end_s=0.08, method="mde", integrator="rk4", dt_s=5e-4)
print(f"pulse: {r.status.value}, closure residual {r.max_closure_residual:.2e}, wall {r.wall_time_s:.2f} s")
print(f"peak contact force {r.peak_contact_force_N:.1f} N, extension {r.max_extension_deg:.2f} deg, "
      f"start free slide {1e3 * r.start_free_slide_m:.1f} mm")
for name, f in r.peak_group_force_N.items():
    print(f"  peak {name} force {f:.1f} N")
print(f"joint opened {len(r.open_intervals)} times")
k = K.kick(dt_s=5e-4)
s = k.summary()
print(f"kick: {k.status.value}, peak tibial angular acceleration {s['raw_peak_tibial_angular_acceleration_rad_s2']:.0f} "
      f"rad/s^2 raw, {s['band_limited_peak_tibial_angular_acceleration_rad_s2']:.0f} band-limited at "
      f"{s['band_limit_Hz']:g} Hz (seed ~360); peak TF {k.peak_tibiofemoral_force_N:.0f} N, "
      f"PF {k.peak_patellofemoral_force_N:.0f} N")
ok = (drawer.converged and r.converged and r.max_closure_residual < 1e-8 and k.converged
      and k.max_closure_residual < 1e-8)
sys.exit(0 if ok else 1)
