"""lowerlimb: Schutte's 3D lower-limb model, inverse dynamics from gait data, and QP-based
muscle force distribution."""
