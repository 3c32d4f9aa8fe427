"""Grid maps, MAPF instances, MovingAI IO, generators and benchmark lookup."""

from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance, random_instance
from mapf_gym.maps.movingai import (
    ScenarioEntry,
    format_map,
    load_instance,
    parse_map,
    parse_scen,
    read_map,
    read_scen,
    write_map,
    write_scen,
)

__all__ = [
    "GridMap",
    "Instance",
    "ScenarioEntry",
    "format_map",
    "load_instance",
    "parse_map",
    "parse_scen",
    "random_instance",
    "read_map",
    "read_scen",
    "write_map",
    "write_scen",
]
