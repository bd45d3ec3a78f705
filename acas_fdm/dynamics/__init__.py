"""Dynamics models behind one interface (:class:`acas_fdm.dynamics.base.Dynamics`)."""
