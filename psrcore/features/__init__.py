"""Features of action-observation windows (paper 000, §III-B and §IV-B)."""

from psrcore.features.indicator import IndicatorFeatures, PrefixIndicatorFeatures
from psrcore.features.rbf import RBFFeatures, gaussian_kernel, median_bandwidth
from psrcore.features.string_kernel import StringKernelFeatures
from psrcore.features.symbolizer import Symbolizer

__all__ = [
    "IndicatorFeatures",
    "PrefixIndicatorFeatures",
    "RBFFeatures",
    "StringKernelFeatures",
    "Symbolizer",
    "gaussian_kernel",
    "median_bandwidth",
]
