// nb_plot_log: learning curves of a training run from its log.jsonl (nb_train): the loss and its terms
// against the step, and each validated sequence's t_err (the net alone) against the step, as PNGs.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/eval/eval_plots.h"
#include "nb/io/path_checks.h"

namespace {

struct Curves {
  std::map<std::string, nb::PlotSeries> losses, t_err;  // by term / by sequence
};

// The train and val lines of `path`; a line that is not a JSON object, or a train/val line without a numeric
// step, is an error naming the file and line.
Curves read_curves(const std::string& path) {
  std::ifstream in(path);
  if (!in) nb::fail(path, ": cannot read the training log");
  Curves c;
  std::string line;
  for (size_t n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) nb::fail(path, ":", n, ": not a JSON object");
    const std::string type = j.value("type", "");
    if (type != "train" && type != "val") continue;
    if (!j.contains("step") || !j["step"].is_number())
      nb::fail(path, ":", n, ": a ", type, " line without a numeric step");
    const double step = j["step"].get<double>();
    const auto add = [&](nb::PlotSeries& s, const std::string& label, const nlohmann::json& v) {
      if (!v.is_number()) return;
      s.label = label;
      s.x.push_back(step);
      s.y.push_back(v.get<double>());
    };
    if (type == "train") {
      for (const char* term : {"loss", "temporal", "stereo", "cycle"})
        if (j.contains(term)) add(c.losses[term], term, j[term]);
    } else if (!j.value("refined", false) && j.contains("t_err_pct")) {
      const std::string seq = j.value("sequence", std::string("?"));
      add(c.t_err[seq], "sequence " + seq, j["t_err_pct"]);
    }
  }
  return c;
}

std::vector<nb::PlotSeries> first_four(const std::map<std::string, nb::PlotSeries>& m) {
  std::vector<nb::PlotSeries> out;
  for (const auto& [key, s] : m)
    if (out.size() < 4 && !s.x.empty()) out.push_back(s);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Learning curves of an nb_train run (its log.jsonl) as PNGs", "nb_plot_log"};
  std::string log, out;
  cli.add_option("--log", log, "The run's log.jsonl")->required();
  cli.add_option("--out", out, "Folder for loss.png and val_t_err.png")->required();
  return nb::run_app(cli, argc, argv, [&] {
    nb::require_input_file(log);
    const std::string loss_png = (std::filesystem::path(out) / "loss.png").string();
    const std::string val_png = (std::filesystem::path(out) / "val_t_err.png").string();
    nb::check_outputs({{"--log", log}}, {{"--out", loss_png}, {"--out", val_png}});
    const Curves c = read_curves(log);
    if (c.losses.empty()) nb::fail(log, ": no train lines with a loss");
    nb::plot_points(loss_png, first_four(c.losses), "step", "loss (weighted terms)", "training loss: " + log);
    std::cout << "nb_plot_log: wrote " << loss_png;
    if (!c.t_err.empty()) {
      nb::plot_points(val_png, first_four(c.t_err), "step", "t_err % (net alone)", "validation: " + log);
      std::cout << ", " << val_png;
    }
    std::cout << "\n";
    return 0;
  });
}
