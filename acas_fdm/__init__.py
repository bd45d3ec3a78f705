"""acas-fdm: Zeghal's symmetrical force fields flown on 6-DOF airliners and point masses.

SI units inside the package (m, s, m/s, rad). Any name holding something else carries
its unit as a suffix (``alt_ft``, ``range_nm``, ``vs_fpm``). Headings are true,
clockwise from north; the local frame is East-North-Up around the scenario's
reference point.
"""

__version__ = "0.1.0"
