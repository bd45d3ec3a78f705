"""Encounter sets: generated two- (or few-) aircraft encounters and what they are judged by.

- :mod:`acas_fdm.encounters.envelope`: the true-airspeed range a type can fly at an altitude;
- :mod:`acas_fdm.encounters.cpa`: closest point of approach of two tracks (trajectory.csv);
- :mod:`acas_fdm.encounters.parametric`: ``[generator] kind = "encounter"``;
- :mod:`acas_fdm.encounters.lincoln`: ``[generator] kind = "lincoln"``, the MIT Lincoln
  Laboratory correlated encounter model.
"""
