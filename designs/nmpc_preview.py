"""Linear against nonlinear MPC with road preview: python designs/nmpc_preview.py  (about 90 s)

Upgraded set, the LQR weights, ISO 8608 class C at 60 km/h, 4 s, seed 7, ratios to the passive car:
the linear mpc-preview with 0.1 s of preview (the same horizon as the NMPC), the NMPC with and
without preview.
"""

import warnings
warnings.filterwarnings("ignore")
import time
from hasctl import registry
from hasctl.parameters import upgraded
from hasctl.closedloop import simulate
from hasctl.synthesis.nmpc import NonlinearMPC
from hasctl.synthesis.mpc import LinearMPC
params=upgraded(); plant,_=registry.build("lqr",params); pas,_=registry.build("passive",params)
from hasctl.roads import iso8608
road=iso8608("C", speed=60/3.6, duration=4.0, seed=7); p0=simulate(pas,None,road).metrics
c=registry.choices()["sets"]["upgraded"]["lqr"]
for name,K in [("mpc-preview 0.1 s (same horizon)", LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True)),
               ("nmpc preview 0.1 s", NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True)),
               ("nmpc no preview", NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"]))]:
    t=time.time(); r=simulate(plant,K,road)
    print(name, {k: round(r.metrics[k]/p0[k],3) for k in ("body_acc_rms","susp_travel_rms","tyre_load_rms_rel")}, "fallbacks", K.info["fallbacks"], "%.0fs"%(time.time()-t), flush=True)
