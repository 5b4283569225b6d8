"""Studies over the run spec: the space of swept fields (`space`), the scores of a stored run (`scores`),
and the sweeps that run every point of a space as normal runs (`feeder`)."""
