import ctypes
ctypes.string_at(0)
def make(dim, mean, sigma, seed):
    raise AssertionError
