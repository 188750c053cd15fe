"""Gain design for labs 5–7: PD on b/s², successive loop closure with saturation limits, and the
integrator gain on a root locus; plus the gains file that ties design to simulation and export."""
