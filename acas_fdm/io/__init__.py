"""Files in and out: scenario files (TOML) and, elsewhere, the reports."""

from acas_fdm.io.scenario_file import load_scenario, parse_scenario, scenario_to_dict

__all__ = ["load_scenario", "parse_scenario", "scenario_to_dict"]
