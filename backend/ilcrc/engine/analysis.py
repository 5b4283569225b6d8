def analyse(spec):
    raise NotImplementedError
