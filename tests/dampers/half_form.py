"""A kernel form with only some of its functions, for the registration test."""


def pack(damper):
    raise NotImplementedError


def force(p, sc, d, v, z, rate):
    raise NotImplementedError
