"""Studies over the run spec, sweeps and tunings alike: the space of studied fields (`space`), the scores of a
stored run (`scores`), what a tuning minimises (`objective`), its TPE sampler (`tpe`), the thread that runs
every study's points as normal runs (`driver`), and a study as the API shows it (`views`)."""
