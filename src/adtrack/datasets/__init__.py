"""Datasets: the Sequence type and the loaders of the UAV benchmarks' on-disk layouts."""

from .annotations import parse_boxes, polygon_to_bbox, read_boxes, read_result_file, write_boxes
from .loaders import (
    KINDS,
    UAV123_ATTRIBUTES,
    Dataset,
    detect_layout,
    list_frames,
    load_dataset,
    load_image_folder,
    load_otb,
    load_otb_sequence,
    load_uav123,
    load_uavdark135,
    load_uavdt,
    load_vot,
    natural_key,
    shared_sequences,
    uav123_subsequences,
)
from .sequence import Sequence, read_frame

__all__ = [
    "KINDS",
    "UAV123_ATTRIBUTES",
    "Dataset",
    "Sequence",
    "detect_layout",
    "list_frames",
    "load_dataset",
    "load_image_folder",
    "load_otb",
    "load_otb_sequence",
    "load_uav123",
    "load_uavdark135",
    "load_uavdt",
    "load_vot",
    "natural_key",
    "parse_boxes",
    "polygon_to_bbox",
    "read_boxes",
    "read_frame",
    "read_result_file",
    "shared_sequences",
    "uav123_subsequences",
    "write_boxes",
]
