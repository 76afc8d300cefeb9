"""

Every size a user can set, with its limit (cpp/include/flexarm/core/limits.hpp,
docs/limits.md). The Python package checks with these numbers and functions, so a size is
refused with the same message before Python or C++ allocates anything.
"""
from __future__ import annotations
import typing
__all__: list[str] = ['MAX_CHART_POINTS', 'MAX_DELAY_LINE', 'MAX_DELAY_SAMPLES', 'MAX_DELAY_SCAN', 'MAX_MODES', 'MAX_NODES', 'MAX_RK4_STEPS', 'MAX_ROOTS', 'MAX_SAMPLES', 'MAX_SHAPER_IMPULSES', 'MAX_SHAPER_SAMPLES', 'MAX_STATES', 'MAX_SUBSTEPS', 'MAX_SWEEP_POINTS', 'MAX_SWEEP_SAMPLES', 'MAX_TRAJECTORY_BYTES', 'check_count', 'check_delay_samples', 'check_delay_scan', 'check_nodes', 'check_run_size', 'format_bytes', 'trajectory_bytes']
def check_count(name: str, value: typing.SupportsFloat | typing.SupportsIndex, lo: typing.SupportsFloat | typing.SupportsIndex, hi: typing.SupportsFloat | typing.SupportsIndex, what: str) -> None:
    """
    Refuse a count that is not an integer in [lo, hi]; ``what`` says what the count would need.
    
    Raises
    ------
    InvalidParameterError
    """
def check_delay_samples(name: str, d: typing.SupportsFloat | typing.SupportsIndex, n: typing.SupportsInt | typing.SupportsIndex) -> None:
    """
    Refuse a sampled-loop delay of more than MAX_DELAY_SAMPLES samples (n: loop states).
    """
def check_delay_scan(max_delay_samples: typing.SupportsFloat | typing.SupportsIndex, n: typing.SupportsInt | typing.SupportsIndex) -> None:
    """
    Refuse a delay scan past MAX_DELAY_SCAN samples (n: loop states).
    """
def check_nodes(nodes: typing.SupportsFloat | typing.SupportsIndex) -> None:
    """
    Refuse more Chebyshev nodes than MAX_NODES (InvalidParameterError).
    """
def check_run_size(duration_s: typing.SupportsFloat | typing.SupportsIndex, rate_hz: typing.SupportsFloat | typing.SupportsIndex, substeps: typing.SupportsFloat | typing.SupportsIndex, n_states: typing.SupportsInt | typing.SupportsIndex = 0, runs: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> None:
    """
    Refuse runs too large for the limits: samples, substeps, RK4 steps, trajectory memory.
    
    Parameters
    ----------
    duration_s, rate_hz : float
        Simulated time, s, and control rate, Hz (finite, > 0).
    substeps : float
        RK4 steps per control period.
    n_states : int
        States of the model (0: not known yet; memory is then not checked).
    runs : float
        Runs held in memory at once.
    
    Raises
    ------
    InvalidParameterError
        Naming the size, the memory or work it would need and the limit.
    """
def format_bytes(bytes: typing.SupportsFloat | typing.SupportsIndex) -> str:
    """
    '44.7 GiB', '3.2 MiB'.
    """
def trajectory_bytes(samples: typing.SupportsFloat | typing.SupportsIndex, n_states: typing.SupportsInt | typing.SupportsIndex) -> float:
    """
    Bytes of one run's trajectory: samples x (n_states + 6) doubles.
    """
MAX_CHART_POINTS: float = 100000.0
MAX_DELAY_LINE: int = 1000000
MAX_DELAY_SAMPLES: int = 500
MAX_DELAY_SCAN: int = 100
MAX_MODES: int = 50
MAX_NODES: int = 1000
MAX_RK4_STEPS: float = 10000000000.0
MAX_ROOTS: int = 1000
MAX_SAMPLES: float = 20000000.0
MAX_SHAPER_IMPULSES: float = 10000.0
MAX_SHAPER_SAMPLES: float = 1000000.0
MAX_STATES: int = 102
MAX_SUBSTEPS: float = 100000.0
MAX_SWEEP_POINTS: float = 1000000.0
MAX_SWEEP_SAMPLES: float = 10000000000.0
MAX_TRAJECTORY_BYTES: float = 4294967296.0
