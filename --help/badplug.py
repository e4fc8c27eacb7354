
import ctypes, os, time
import numpy as np

class _Opt:
    def __init__(self, dim, mean, sigma, seed, how):
        self.dim, self.how = dim, how
        self.mean, self.cov = np.zeros(dim), np.eye(dim)
    def ask(self):
        if self.how == "segv":
            ctypes.string_at(0)
        if self.how == "exit":
            os._exit(7)
        if self.how == "hang":
            time.sleep(3600)
        if self.how == "raise":
            raise RuntimeError("plug-in broke in ask")
        return np.zeros((4, self.dim))
    def tell(self, X, r):
        pass
    def stop(self):
        return None

def segv(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "segv")
def exit7(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "exit")
def hang(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "hang")
def broken(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "raise")
