"""Grid maps, MAPF instances, MovingAI IO, generators and benchmark lookup."""

from mapf_gym.maps.benchmarks import (
    ALIASES,
    BENCHMARK_MAPS,
    GeneratedMapWarning,
    MapSource,
    canonical_name,
    data_dir,
    find_scen,
    list_scens,
    load_map,
    locate_map,
)
from mapf_gym.maps.generate import generate_map
from mapf_gym.maps.generators import (
    empty_map,
    maze_map,
    random_map,
    room_map,
    warehouse_map,
)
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
from mapf_gym.maps.resolve import resolve_instance

__all__ = [
    "ALIASES",
    "BENCHMARK_MAPS",
    "GeneratedMapWarning",
    "MapSource",
    "canonical_name",
    "data_dir",
    "empty_map",
    "find_scen",
    "generate_map",
    "list_scens",
    "load_map",
    "locate_map",
    "maze_map",
    "random_map",
    "resolve_instance",
    "room_map",
    "warehouse_map",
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
