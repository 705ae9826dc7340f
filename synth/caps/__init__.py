"""CAPS: constraint-based automatic placement of objects on surfaces (Xu, Stewart, Fiume).

Floor-level furniture is laid out by the PBD solver; objects that rest on
other objects (books on shelves, plates on tables) are placed here, with a
semantic database, Minkowski spatial planning, dropping, piles and scenarios.
Pure: numpy and shapely only, no files.
"""

from synth.caps.minkowski import (
    convex_pieces,
    convex_xy,
    forbidden_translations,
    minkowski_difference,
    minkowski_sum_convex,
    minkowski_sums_convex,
    safe_translations,
)
from synth.caps.objects import CapsResult, PlacedObject, PlaceRequest, Unplaced
from synth.caps.placement import CapsLayout, place_objects
from synth.caps.requests import request_from_dict, requests_from_dicts
from synth.caps.planning import Away, Near, RequestError, Surface, SupportObject, surfaces_of
from synth.caps.semantics import (
    CapsError,
    ClassInfo,
    Orientation,
    SemanticDB,
    SemanticsError,
    UnknownClassError,
    UnknownScenarioError,
    merge_semantics,
)

__all__ = [
    "Away", "CapsError", "CapsLayout", "CapsResult", "ClassInfo", "Near", "Orientation", "PlaceRequest",
    "PlacedObject", "RequestError", "SemanticDB", "SemanticsError", "Surface", "SupportObject",
    "UnknownClassError", "UnknownScenarioError", "Unplaced", "convex_pieces", "convex_xy",
    "forbidden_translations", "merge_semantics", "minkowski_difference", "minkowski_sum_convex",
    "minkowski_sums_convex", "place_objects", "request_from_dict", "requests_from_dicts", "safe_translations", "surfaces_of",
]
