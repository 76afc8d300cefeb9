// Checks an example's trajectories against flexarm::simulate() (the loop the Python package
// runs) on the paper's scenario: example_reference_check <trajectories.csv>.
// The CSV has a header line and rows "controller,k,t,u,x_1..x_n" for controllers dfs, pd and
// lqr, k = 0..N. Every state and torque must agree to 1e-12 (relative to 1 + the largest
// magnitude of its column). Exit status 0 if all do, 1 otherwise, 2 for a malformed file.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/sim/simulate.hpp"
#include "paper_scenario.hpp"

namespace {

constexpr double kTolerance = 1e-12;

struct Row {
  long k;
  double t, u;
  std::vector<double> x;
};

int malformed(const std::string& what) {
  std::fprintf(stderr, "example_reference_check: %s\n", what.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace flexarm::test;
  if (argc != 2) return malformed("usage: example_reference_check <trajectories.csv>");
  std::ifstream in(argv[1]);
  if (!in) return malformed(std::string("cannot read ") + argv[1]);

  const flexarm::AmmModel model = paper_model();
  const int nx = model.n_states();
  std::map<std::string, std::vector<Row>> runs;
  std::string line;
  std::getline(in, line);  // header
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::stringstream fields(line);
    std::string name, cell;
    std::getline(fields, name, ',');
    std::vector<double> values;
    while (std::getline(fields, cell, ',')) values.push_back(std::strtod(cell.c_str(), nullptr));
    if (values.size() != static_cast<std::size_t>(3 + nx)) {
      return malformed("line " + std::to_string(number) + " has " +
                       std::to_string(values.size() + 1) + " fields, expected " +
                       std::to_string(4 + nx));
    }
    runs[name].push_back(
        Row{std::lround(values[0]), values[1], values[2], {values.begin() + 3, values.end()}});
  }

  const flexarm::SimulationOptions options = paper_options();
  const std::map<std::string, flexarm::Controller> controllers = {
      {"dfs", flexarm::DelayedFeedbackController(kDfsK, kDfsDelaySamples)},
      {"pd", flexarm::PdController(kPdKp, kPdKd)},
      {"lqr", flexarm::StateFeedbackController(paper_lqr_gain(model))},
  };
  int status = 0;
  for (const auto& [name, controller] : controllers) {
    const auto it = runs.find(name);
    if (it == runs.end()) return malformed("no rows for controller " + name);
    const std::vector<Row>& rows = it->second;
    const flexarm::SimulationResult ref = flexarm::simulate(model, controller, paper_x0(), options);
    if (rows.size() != static_cast<std::size_t>(ref.time.size())) {
      return malformed(name + ": " + std::to_string(rows.size()) + " rows, expected " +
                       std::to_string(ref.time.size()));
    }
    const double u_scale = 1.0 + ref.control.cwiseAbs().maxCoeff();
    const Eigen::VectorXd x_scale =
        Eigen::VectorXd::Ones(nx) + ref.states.cwiseAbs().colwise().maxCoeff().transpose();
    double worst = 0.0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      const auto k = static_cast<Eigen::Index>(i);
      if (r.k != static_cast<long>(i) || std::abs(r.t - ref.time(k)) > 1e-12) {
        return malformed(name + ": row " + std::to_string(i) + " has k = " + std::to_string(r.k) +
                         ", t = " + std::to_string(r.t));
      }
      worst = std::max(worst, std::abs(r.u - ref.control(k)) / u_scale);
      for (int j = 0; j < nx; ++j) {
        worst = std::max(
            worst, std::abs(r.x[static_cast<std::size_t>(j)] - ref.states(k, j)) / x_scale(j));
      }
    }
    const bool ok = worst <= kTolerance;
    std::printf(
        "%-4s %zu samples: largest scaled difference from flexarm::simulate %.3g (%s %.0e)\n",
        name.c_str(), rows.size(), worst, ok ? "<=" : "EXCEEDS", kTolerance);
    if (!ok) status = 1;
  }
  return status;
}
