"""Study: experiments run and analysed together, above :mod:`hazardval.analysis`.

The analysis reads datasets; a study runs the sweeps it needs and analyses them:

- :mod:`~hazardval.study.fit`: per-cell errors of a sweep against the paper's Tables 2 and 3;
- :mod:`~hazardval.study.calibration`: the search for the reading of the unstated settings that
  reproduces Table 2, its engine and the shipped profile's check;
- :mod:`~hazardval.study.readings`: the paper's sentences behind each searched reading;
- :mod:`~hazardval.study.robustness`: the claims over a designed set of readings;
- :mod:`~hazardval.study.controls`: the sweeps of the claims' negative controls.
"""
