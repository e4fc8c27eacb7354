"""Estimators: how a surrogate's coefficients are learned, on any feature map (:mod:`more.maps`).

* :mod:`more.estimators.ls`: ridge regression on the sample pool (LS and its forms by map);
* :mod:`more.estimators.rls`: recursive least squares, a Kalman belief carried between fits
  (:mod:`more.kalman`);
* :mod:`more.estimators.kf`: RLS with a prediction step and a noise belief, each sample once;
* :mod:`more.estimators.blr`: Bayesian regression in random projections (original MORE);
* :mod:`more.estimators.auto`: the automatic choice among maps (LSAuto, RLSAuto);
* :mod:`more.estimators.ridge`: the ridge solve and its closed-form leave-one-out error.
"""
