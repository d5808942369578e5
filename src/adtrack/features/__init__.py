"""Per-cell feature maps of the ADTrack/BACF family: gray, fHOG and Color Names, and their stack."""

from .colornames import colornames_feature, load_cn_table
from .fhog import fhog
from .gray import gray_feature
from .stack import FEATURE_CHANNELS, FeatureStack

__all__ = ["FEATURE_CHANNELS", "FeatureStack", "colornames_feature", "fhog", "gray_feature", "load_cn_table"]
