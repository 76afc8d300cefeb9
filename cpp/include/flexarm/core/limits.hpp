#pragma once
/// @file
/// Every size a user can set, with its limit, in one place (docs/limits.md gives each value
/// and why it is where it is). Each check runs before anything is allocated and throws
/// InvalidArgument with the size asked for, the memory or work it would need, and the limit.
/// The Python package reads the same numbers through the bindings (flexarm._core.limits).
///
/// Sizes are passed as double so that an absurd request (duration 1e300 s) is reported as
/// such instead of overflowing an integer first.
///
/// The constants are header-only, so the runtime (flexarm::runtime, which links no core
/// library) reads kMaxDelayLine from here too.

#include <cstdint>
#include <string>

namespace flexarm::limits {

/// Samples of one simulated run, duration_s * rate_hz: 20000 s at 1 kHz (the paper's runs
/// are 2 s), 1.8 GiB of trajectory for the 2-mode model.
inline constexpr double kMaxSamples = 2e7;
/// Trajectory memory held at once by one run or one batch of runs, bytes (4 GiB of the 24 GiB
/// machine: the Python side may hold two or three copies while it writes CSV and spectra).
inline constexpr double kMaxTrajectoryBytes = 4.0 * 1024.0 * 1024.0 * 1024.0;
/// RK4 steps per control period. 1e5 steps of 10 ns at 1 kHz; the step map costs
/// substeps n^3 flops at set-up (1e11 for 50 modes, tens of seconds).
inline constexpr double kMaxSubsteps = 1e5;
/// RK4 steps of one run, duration_s * rate_hz * substeps: past 1e10 steps the rounding
/// accumulated by the steps (~sqrt(N) eps) is above any truncation error they could remove.
inline constexpr double kMaxRk4Steps = 1e10;
/// Assumed modes of an AmmModel: mode 50 of the paper's beam is 22 kHz, 1,700 times the first,
/// and RK4 at 1 kHz needs 1,710 substeps for it; the study uses 2.
inline constexpr int kMaxModes = 50;
/// States of any linear plant (a state-space plant): those of an AMM model of kMaxModes.
inline constexpr int kMaxStates = 2 * (kMaxModes + 1);
/// Points of one parameter sweep (the product of the grid's axes): about 1 kB of results each.
inline constexpr double kMaxSweepPoints = 1e6;
/// Samples simulated by one sweep, points * (duration_s * rate_hz + 1): about 10 min at the
/// sweep rate of docs/performance.md (10,000 points of 2001 samples in 1.26 s).
inline constexpr double kMaxSweepSamples = 1e10;
/// Points of one stability chart (gains x delays) or one roots-versus-delay curve (delays):
/// each is a collocation eigenproblem of up to n + 400 unknowns.
inline constexpr double kMaxChartPoints = 1e5;
/// Chebyshev collocation nodes M: an eigenproblem of n + M unknowns (1000: about 12 s on this
/// 2-core machine under load; the automatic choice stays at or below 400).
inline constexpr int kMaxNodes = 1000;
/// Rightmost roots asked for (per delay).
inline constexpr int kMaxRoots = 1000;
/// Delay of the sampled-loop analysis, samples: an eigenproblem of n + d unknowns (500: about
/// 1 s; tau = 0.5 s at 1 kHz, a hundred times the paper's delay).
inline constexpr int kMaxDelaySamples = 500;
/// Largest d scanned for the largest stable sampled delay: the scan solves an eigenproblem of
/// n + d unknowns for every d up to here, a cost that grows like d^4 (to 100: 0.1 s; to 300:
/// 20 s; the former 1000: most of an hour). A scan that reaches it reports a lower bound.
inline constexpr int kMaxDelayScan = 100;

/// Samples spanned by a digital input shaper (its length L = duration / T + 1): 1e6 samples,
/// 1000 s at 1 kHz (the paper's 2-mode ZV shaper spans 0.2 s). The design allocates L weights,
/// the loop's shaper 3 L words; a first mode slow enough to need more is no flexible arm.
inline constexpr double kMaxShaperSamples = 1e6;
/// Impulses of a multi-mode shaper before coincident ones merge: the product of the modes'
/// impulse counts (the convolution of Eq. (S8) grows as k^n: 4^8 = 65536 for a ZVDD shaper of
/// 8 modes). 1e4: 6 modes of ZVDD or two-hump EI, 8 of ZVD, EI or UM-ZV, 13 of ZV.
inline constexpr double kMaxShaperImpulses = 1e4;
/// Delay of a delay line of Dynamic capacity (runtime/delay_line.hpp; the DFS controller of
/// the loop, the C API's flexarm_dfs_create): 1e6 samples, 8 MB, 1000 s at 1 kHz; the
/// paper's delay is 5 samples.
inline constexpr int kMaxDelayLine = 1000000;

/// Checks the RK4 steps per control period of a step map (rk4_step_map, a run).
/// @throws InvalidArgument for a value that is not an integer >= 1, or above kMaxSubsteps,
///   giving the matrix products it would need.
void check_substeps(double substeps);

/// Checks the length of a digital shaper, `samples` = its duration / T + 1 (any value, also
/// inf or NaN), at sample period T (s), before it is allocated.
/// @throws InvalidArgument giving the duration, the memory and the limit kMaxShaperSamples.
void check_shaper_samples(double samples, double duration_s, double sample_period);

/// Checks the impulses of a multi-mode shaper, the product of its modes' impulse counts.
/// @throws InvalidArgument naming the modes, the kind and the limit kMaxShaperImpulses.
void check_shaper_impulses(double impulses, int modes, const char* kind);

/// Bytes of one run's trajectory as simulate() returns it: samples x (n_states + 6) doubles
/// (time, states, control, the four outputs).
double trajectory_bytes(double samples, int n_states) noexcept;

/// "44.7 GiB", "3.2 MiB", "512 B".
std::string format_bytes(double bytes);

/// Checks the size of `runs` runs of duration_s at rate_hz with `substeps` RK4 steps per
/// period and n_states states, held in memory at once: samples, substeps, RK4 steps and
/// trajectory memory (n_states = 0: the model is not known yet; the memory is then not
/// checked, and messages give the lower bound of a 1-mode model). duration_s and rate_hz must
/// already be finite and > 0.
/// @throws InvalidArgument naming the size, the memory or work it needs and the limit.
void check_run_size(double duration_s, double rate_hz, double substeps, int n_states = 0,
                    double runs = 1.0);

/// Checks an integer count `value` (named `name`) against [lo, hi]; `what` says what the count
/// would need ("an eigenproblem of 5006 unknowns, 191 MiB"), for the message.
/// @throws InvalidArgument "name must be an integer >= lo, got value" or
/// "name = value is too large (what); the limit is hi".
void check_count(const char* name, double value, double lo, double hi, const char* what);

/// Checks Chebyshev collocation nodes (0: automatic; else >= 2) against kMaxNodes.
/// @throws InvalidArgument giving the eigenproblem it would need.
void check_nodes(double nodes);

/// Checks a delay of d samples of the sampled-loop analysis of a loop with n states against
/// kMaxDelaySamples (an eigenproblem of n + d unknowns).
/// @throws InvalidArgument naming `name`, the eigenproblem and the limit.
void check_delay_samples(const char* name, double d, int n);

/// Checks the scan limit max_delay_samples (0: automatic) against kMaxDelayScan.
/// @throws InvalidArgument giving the eigenproblems the scan would solve.
void check_delay_scan(double max_delay_samples, int n);

}  // namespace flexarm::limits
