#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/sim/batch_metrics.hpp"

namespace py = pybind11;

namespace flexarm::python {

namespace {

/// simulate_batch_metrics()'s status codes, in the order of BatchStatus::Kind.
constexpr const char* kStatusNames[] = {"ok", "invalid", "numerical", "other", "divergent"};

/// psd_bins as the C++ batch reads them: a 2-D array of integers (not floats: a bin is an
/// index), each -1 or a bin; the range against the segment is checked in C++.
Eigen::MatrixXi as_bins(const py::object& value, long long segment) {
  const py::array array = py::array::ensure(value);
  if (!array || array.ndim() != 2 || (array.dtype().kind() != 'i' && array.dtype().kind() != 'u')) {
    throw InvalidArgument("psd_bins must be a 2-D array of integers (one row per batch item)");
  }
  if (array.shape(1) > std::max<long long>(segment, 0) / 2 + 1) {  // before it is copied
    detail::require(false, "psd_bins columns",
                    ("at most the psd_segment / 2 + 1 = " +
                     std::to_string(std::max<long long>(segment, 0) / 2 + 1) + " bins of a segment")
                        .c_str(),
                    static_cast<double>(array.shape(1)));
  }
  const auto wide = array.cast<py::array_t<long long, py::array::c_style | py::array::forcecast>>();
  Eigen::MatrixXi bins(wide.shape(0), wide.shape(1));
  const auto view = wide.unchecked<2>();
  for (py::ssize_t r = 0; r < wide.shape(0); ++r) {
    for (py::ssize_t c = 0; c < wide.shape(1); ++c) {
      const long long k = view(r, c);
      if (k < -1 || k > (1LL << 30)) {
        detail::require(false, "psd_bins entry", "-1 (none) or a bin >= 0", static_cast<double>(k));
      }
      bins(r, c) = static_cast<int>(k);
    }
  }
  return bins;
}

}  // namespace

void bind_batch_metrics(py::module_& m) {
  m.attr("BATCH_STATUS") = py::make_tuple(kStatusNames[0], kStatusNames[1], kStatusNames[2],
                                          kStatusNames[3], kStatusNames[4]);
  m.def(
      "simulate_batch_metrics",
      [](const py::list& items, const Eigen::Ref<const Eigen::VectorXd>& residual_from_s,
         double rate_hz, double duration_s, long long substeps, const std::string& integrator,
         double rtol, double atol, const std::string& method, long max_steps, int threads,
         double divergence_factor, double settling_band, double steady_window, bool hub_angle,
         const py::object& psd_bins, long long psd_segment, long long psd_overlap) {
        BatchInput input = parse_batch_items(items);
        // only a few trajectories per thread are held at once, whatever the batch size
        const double held = std::min<double>(64.0, std::max<std::size_t>(1, input.items.size()));
        const SimulationOptions options =
            make_options(rate_hz, duration_s, substeps, integrator, rtol, atol, method, max_steps,
                         divergence_factor, input.first_states, held);
        const MetricOptions metric_options{settling_band, steady_window, hub_angle};
        std::optional<SpectralBins> spectral;
        Eigen::MatrixXd density;
        if (!psd_bins.is_none()) {
          spectral = SpectralBins{static_cast<Eigen::Index>(psd_segment),
                                  static_cast<Eigen::Index>(psd_overlap),
                                  as_bins(psd_bins, psd_segment)};
        } else if (psd_segment != 0 || psd_overlap != 0) {
          throw InvalidArgument("psd_segment and psd_overlap need psd_bins");
        }
        std::vector<BatchStatus> statuses;
        std::vector<RunMetrics> metrics;
        {
          py::gil_scoped_release release;
          metrics =
              simulate_batch_metrics(input.items, residual_from_s, options, metric_options,
                                     statuses, threads, spectral ? &*spectral : nullptr, &density);
        }
        const auto count = static_cast<py::ssize_t>(metrics.size());
        py::array_t<bool> stable(count);
        py::array_t<std::int8_t> status(count);
        py::array_t<double> settling(count), peak(count), rms(count), torque(count),
            residual(count), u_rms(count), hub_settling(count), hub_steady(count);
        py::list errors;
        for (py::ssize_t i = 0; i < count; ++i) {
          const RunMetrics& r = metrics[static_cast<std::size_t>(i)];
          stable.mutable_at(i) = r.stable;
          status.mutable_at(i) =
              static_cast<std::int8_t>(statuses[static_cast<std::size_t>(i)].kind);
          settling.mutable_at(i) = r.settling_time_s;
          peak.mutable_at(i) = r.tip_peak;
          rms.mutable_at(i) = r.tip_rms;
          torque.mutable_at(i) = r.torque_peak;
          residual.mutable_at(i) = r.residual;
          u_rms.mutable_at(i) = r.control_rms;
          hub_settling.mutable_at(i) = r.hub_settling_time_s;
          hub_steady.mutable_at(i) = r.hub_steady_state;
          const BatchStatus& s = statuses[static_cast<std::size_t>(i)];
          errors.append(s.ok() ? py::object(py::none()) : py::object(py::str(s.message)));
        }
        py::dict out;
        out["status"] = status;
        out["stable"] = stable;
        out["settling_time_s"] = settling;
        out["tip_peak"] = peak;
        out["tip_rms"] = rms;
        out["torque_peak"] = torque;
        out["residual"] = residual;
        out["control_rms"] = u_rms;
        if (hub_angle) {
          out["hub_angle_settling_time_s"] = hub_settling;
          out["hub_angle_steady_state"] = hub_steady;
        }
        if (spectral) out["psd"] = std::move(density);
        out["errors"] = errors;
        return out;
      },
      py::arg("items"), py::arg("residual_from_s"), py::arg("rate_hz") = 1000.0,
      py::arg("duration_s") = 2.0, py::arg("substeps") = 1, py::arg("integrator") = "rk4",
      py::arg("rtol") = CvodeOptions{}.rtol, py::arg("atol") = CvodeOptions{}.atol,
      py::arg("method") = "bdf", py::arg("max_steps") = CvodeOptions{}.max_steps,
      py::arg("threads") = 0, py::kw_only(), py::arg("divergence_factor") = 0.0,
      py::arg("settling_band") = 0.02, py::arg("steady_window") = 0.05,
      py::arg("hub_angle") = false, py::arg("psd_bins") = py::none(), py::arg("psd_segment") = 0,
      py::arg("psd_overlap") = 0,
      R"doc(
:func:`simulate_batch` that returns each run's metrics instead of its trajectories (C++, all
cores, the GIL released; memory: a few trajectories per thread).

Parameters
----------
items : list of (model, controller, x0) or (model, controller, x0, signals)
    As for :func:`simulate_batch`.
residual_from_s : ndarray, shape (B,)
    Per run, when its maneuver ends (the reference stops), s: the residual vibration is
    measured from there.
rate_hz, duration_s, substeps, integrator, rtol, atol, method, max_steps, threads
    As for :func:`simulate_batch`.
divergence_factor : float
    As for :func:`simulate`; a divergent run has status 'divergent' and NaN metrics.
settling_band : float
    Settled within this fraction of the peak deviation, in (0, 1).
steady_window : float
    Final fraction of the run whose mean is the steady state, in (0, 0.5].
hub_angle : bool
    Also the hub angle's settling time and steady state (one more pass over each run).
psd_bins : ndarray of int, shape (B, P), optional
    Per run, Welch PSD bins k of its tip deflection (frequency k rate / psd_segment; -1:
    none): the density as :func:`flexarm.analysis.psd.psd_at` takes it (Hann segments of
    psd_segment samples overlapping by psd_overlap, each segment's mean removed, one-sided).
psd_segment, psd_overlap : int
    Welch's segment and overlap, samples (8 <= psd_segment <= samples, 0 <= psd_overlap <
    psd_segment), with psd_bins.

Returns
-------
dict of ndarray (B,)
    'status': int8 index into BATCH_STATUS ('ok', 'invalid', 'numerical', 'other',
    'divergent'); 'stable' (bool: completed, and the tip deflection's largest deviation from
    its steady state is smaller in the second half of the run than in the first); 'settling_time_s' (tip deflection, s,
    NaN if not settled); 'tip_peak' and 'tip_rms' (m); 'torque_peak' (N m); 'residual'
    (max |tip deflection| from residual_from_s on, m); 'control_rms' (N m); with hub_angle
    'hub_angle_settling_time_s' (s, NaN if not settled) and 'hub_angle_steady_state' (rad);
    with psd_bins 'psd' (B, P), m^2/Hz, NaN where -1 or the run did not complete;
    NaN metrics for a run that did not complete; 'errors': a list, None or the message.
)doc");
}

}  // namespace flexarm::python
