import numpy as np, slycot, sys, time, traceback
from lvhinf.core.hinf import hinf_state_feedback
from lvhinf.errors import LvhinfError
def ab13(A,B,C,D):
    n,m=B.shape;p=C.shape[0]
    g,f=slycot.ab13dd('C','I','N','D',n,m,p,A,np.eye(n),B,C,D); return g
rng=np.random.default_rng(int(sys.argv[1]))
for trial in range(int(sys.argv[2])):
    nx=int(rng.integers(1,6)); nw=int(rng.integers(1,4)); nu=int(rng.integers(1,4))
    nzx=int(rng.integers(0,4)); nz=nzx+nu
    A=rng.standard_normal((nx,nx))*rng.choice([0.3,1,3])
    B1=rng.standard_normal((nx,nw)); B2=rng.standard_normal((nx,nu))
    C1=rng.standard_normal((nz,nx))
    D12=rng.standard_normal((nz,nu)) if trial%2 else np.vstack([np.zeros((nzx,nu)),np.eye(nu)])
    D11=rng.standard_normal((nz,nw))*rng.choice([0,0,0.3,1]) 
    if trial%7==3:
        T=np.diag(10**rng.uniform(-4,4,nx)); A=T@A@np.linalg.inv(T); B1=T@B1; B2=T@B2; C1=C1@np.linalg.inv(T)
    t=time.time()
    try:
        r=hinf_state_feedback(A,B1,B2,C1,D12,D11)
    except LvhinfError as e:
        dt=time.time()-t
        print("LV",trial,type(e).__name__,str(e)[:150], f"{dt:.1f}s"); continue
    except Exception as e:
        print("RAW",trial,type(e).__name__,e); traceback.print_exc(); continue
    dt=time.time()-t
    Acl=A-B2@r.K; Ccl=C1-D12@r.K
    ev=np.linalg.eigvals(Acl)
    g=ab13(Acl,B1,Ccl,D11) if ev.real.max()<0 else np.inf
    flag = "" if g<=r.gamma*(1+1e-7) and r.gamma_lower<=r.gamma_opt<=r.gamma else "VIOL"
    if flag or dt>30: print("RES",trial,flag,nx,nw,nu,nz,"gamma",r.gamma,"lo",r.gamma_lower,"opt",r.gamma_opt,"ab13",g,f"{dt:.1f}s")
print("done")
