# The compiled per-tick path (README "Two controllers, one control law" and "Two GRF estimates,
# one equation"): the trot controller's state read, control tick and joint law, and the contact
# tracker's GRF estimate (and, without the realised-force option, the tracker itself), as numba
# kernels. Both agree with the reference to rounding, not bit
# for bit, so runs with this file are nearby runs of the README's, not the same runs; every
# figure the README reports comes from the reference. The first run on a machine compiles the
# kernels (~25 s), later runs load them.
# Use: go2trav walk|collect|map|trials|campaign|stream|bench ... --config configs/compiled.yaml
controller:
  backend: compiled
contacts:
  grf:
    backend: compiled
