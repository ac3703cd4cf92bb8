"""The T = 1.0 s train's phase and amplitude along the flume against linear theory.

    python tools/gauge_line.py docs/validation/runs/regular_train_T1.0_line 3.0 5.0

For every gauge (and the paddle's own, at its offset) the complex amplitude at 1 Hz over the
window, over linear theory's wave for the paddle's recorded motion (Biesel, linear k; the near
field at the paddle's gauge), and the wavenumber of the phase's slope over 0.1-0.55 m and
0.6-1.05 m.  A diagnostic of the absorbing paddle's near field, kept so its numbers can be
remade.
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from pysph_driver import waves  # noqa: E402
from pysph_driver.analysis import harmonic_amplitudes  # noqa: E402
from pysph_driver.output import RunFile  # noqa: E402

run=sys.argv[1]
w0,w1=float(sys.argv[2]),float(sys.argv[3])
T=1.0
with RunFile(run) as rf:
    t,x,eta=rf.gauges()
    p=rf.series('paddle')
    case=rf.case()
d=case.water.still_water_depth
D=case.paddle.gauge_distances(case.particles.dp)[0]
om=2*math.pi/T
k=float(waves.wavenumber(T,d))
Tb=float(waves.biesel_piston(k*d))
E=float(waves.piston_near_field(1/T,d,D))
dt=0.01
n=int(round((w1-w0)/dt))
tu=w0+dt*np.arange(n)
amp=lambda tt,yy: harmonic_amplitudes(np.interp(tu,tt[np.isfinite(yy)],yy[np.isfinite(yy)]),dt,T,(tu[0],tu[-1]),t0=tu[0],n_harmonics=1)[0,0]
X=amp(p['time'],p['x'])
Eg=amp(p['time'],p['eta_measured'])
xs=np.array([D]+list(x))
Z=np.array([Eg]+[amp(t,e) for e in eta])
lin=np.array([1j*Tb*np.exp(-1j*k*xx)*X for xx in xs])
lin[0]+=E*X
r=Z/lin
print(f"window {w0}-{w1}, X = {abs(X)*1e3:.2f} mm; rho = measured / linear (Biesel, linear k, near field at the paddle gauge only)")
for xx,rr,zz in zip(xs,r,Z):
    print(f"  x={xx:.3f}  |eta|={abs(zz)*1e3:.2f} mm  gain {abs(rr):.3f}  phase {math.degrees(np.angle(rr)):7.1f}")
ph=np.unwrap(np.angle(Z))
for lo,hi in ((0.1,0.55),(0.6,1.05),(0.1,1.05)):
    s=(xs>=lo-1e-9)&(xs<=hi+1e-9)
    a=np.polyfit(xs[s],ph[s],1)
    print(f"  k over {lo}-{hi}: {-a[0]:.3f} ({-a[0]/k:.3f} k_lin); phase at the paddle gauge vs the line's extrapolation: {math.degrees(ph[0]-np.polyval(a,D)):.1f} deg")
