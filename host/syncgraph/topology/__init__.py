"""Topologies: the canonical graph table, its TOML form, shorthand families and networkx I/O."""

from syncgraph.topology.build import FAMILIES, build_family
from syncgraph.topology.calibration import DEFAULT_CURVE, Calibration, Curve, load_calibration
from syncgraph.topology.loader import MAX_FILE_BYTES, from_dict, load_topology, loads_topology
from syncgraph.topology.model import Edge, Topology, node_index, node_name, node_names
from syncgraph.topology.nx_io import from_networkx, to_networkx

__all__ = [
    "Calibration", "Curve", "DEFAULT_CURVE", "Edge", "FAMILIES", "MAX_FILE_BYTES", "Topology",
    "build_family", "from_dict", "from_networkx", "load_calibration", "load_topology", "loads_topology",
    "node_index", "node_name", "node_names", "to_networkx",
]
