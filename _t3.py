import numpy as np
d=np.load('/tmp/cl_n/trajectory.npz')
t=d['t']
for k in range(0,len(t),100):
    print(round(t[k],1), np.round(d['est_theta1'][k],3), np.round(d['est_theta2'][k],3),np.round(d['est_theta3'][k],3), np.round(d['est_sigma_min'][k],4), d['est_filled'][k], np.round(np.degrees(d['y'][k]),2))
