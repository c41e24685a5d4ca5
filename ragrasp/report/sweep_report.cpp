#include "ragrasp/report/sweep_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ragrasp/core/files.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/core/text.h"
#include "ragrasp/report/line_chart.h"
#include "ragrasp/report/paper_results.h"
#include "ragrasp/report/run_results.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

const char* const kTsvHeader = "model\tconfig\tstatus\trun\tseconds";
const char* const kChartFile = "accuracy_vs_anchors.png";

// An architecture's name and chart colour (BGR); charts list the architectures in kPaperArchitectureOrder.
struct ArchitectureStyle {
  const char* name;
  cv::Scalar colour;
};
ArchitectureStyle style_of(Architecture a) {
  switch (a) {
    case Architecture::kRara: return {"RARA", {0, 140, 255}};
    case Architecture::kRast: return {"RAST", {0, 160, 0}};
    case Architecture::kRagt2: return {"RAGT-2", {200, 80, 0}};
    case Architecture::kRagt3: return {"RAGT-3", {40, 40, 200}};
  }
  return {"", {}};
}

fs::path resolve(const std::string& path, const fs::path& sweep_dir) {
  const fs::path p(path);
  if (p.is_absolute() || !fs::exists(sweep_dir / p)) return p;
  return sweep_dir / p;
}

// Text for a Markdown table cell.
std::string cell(std::string text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out;
}

// Architecture and anchors from the first of `configs` that loads.
void read_anchors(SweepModel& m, const std::vector<fs::path>& configs) {
  for (const fs::path& path : configs) {
    if (path.empty() || !fs::is_regular_file(path)) continue;
    try {
      const Config config = load_config(path.string());
      m.architecture = config.model.architecture;
      m.anchors = config.model.anchors;
      return;
    } catch (const ConfigError&) {
      // An unreadable config only costs the model its place on the chart; try the next one.
    }
  }
}

void read_run_results(SweepModel& m, const fs::path& run_dir) {
  try {
    const RunResults r = read_results(run_dir.string());
    // A line that points at another model's run would file that model's figures under this one's name.
    if (!same_model(r.model, m.line.model))
      throw std::runtime_error(fmt::format("{}: the results of {}, not of {} (its models.tsv line)",
                                           (run_dir / "results.json").string(), r.model, m.line.model));
    m.results = ModelResults{m.line.model, r.sss, r.nss};
    m.epoch = r.epoch;
    m.epochs = r.epochs;
  } catch (const std::runtime_error& e) {
    m.status = SweepStatus::kFailed;
    m.failure = e.what();
  }
}

// The runs of one model: the lines of the tsv under its name (one per seed, say), in the tsv's order.
struct ModelRuns {
  std::string model;
  std::vector<const SweepModel*> runs;
  std::vector<const SweepModel*> done() const {
    std::vector<const SweepModel*> out;
    for (const SweepModel* m : runs)
      if (m->results) out.push_back(m);
    return out;
  }
};

std::vector<ModelRuns> group_by_model(const std::vector<SweepModel>& models) {
  std::vector<ModelRuns> groups;
  for (const SweepModel& m : models) {
    const auto it =
        std::find_if(groups.begin(), groups.end(), [&](const ModelRuns& g) { return g.model == m.line.model; });
    if (it == groups.end())
      groups.push_back({m.line.model, {&m}});
    else
      it->runs.push_back(&m);
  }
  return groups;
}

// The model's results over its done runs (the one run's own when it has one); none when no run is done.
std::optional<ModelResults> pooled_results(const ModelRuns& g) {
  const auto done = g.done();
  if (done.empty()) return std::nullopt;
  if (done.size() == 1) return done.front()->results;
  std::vector<SweepResult> sss, nss;
  for (const SweepModel* m : done) sss.push_back(m->results->sss), nss.push_back(m->results->nss);
  return ModelResults{g.model, pooled(sss), pooled(nss)};
}

// "RAGT-3/3", or with several runs "RAGT-3/3 (2 runs)", "RAGT-3/3 (1 of 2 runs: 1 pending)".
std::string group_name(const ModelRuns& g) {
  if (g.runs.size() == 1) return g.model;
  const std::size_t done = g.done().size();
  if (done == g.runs.size()) return fmt::format("{} ({} runs)", g.model, done);
  const auto failed = static_cast<std::size_t>(std::count_if(g.runs.begin(), g.runs.end(), [](const SweepModel* m) {
    return !m->results && m->status == SweepStatus::kFailed;
  }));
  const std::size_t pending = g.runs.size() - done - failed;
  std::string missing;
  if (failed > 0) missing += fmt::format("{} failed", failed);
  if (pending > 0) missing += fmt::format("{}{} pending", missing.empty() ? "" : ", ", pending);
  return fmt::format("{} ({} of {} runs: {})", g.model, done, g.runs.size(), missing);
}

// An accuracy of the model: its one run's, or the mean over its runs with their lowest and highest.
std::string accuracy_cell(const ModelRuns& g, double pooled_fraction,
                          const std::function<double(const ModelResults&)>& of_run) {
  const auto done = g.done();
  if (done.size() < 2) return percent(pooled_fraction);
  double low = 1, high = 0;
  for (const SweepModel* m : done) low = std::min(low, of_run(*m->results)), high = std::max(high, of_run(*m->results));
  return fmt::format("{} ({}-{})", percent(pooled_fraction), percent(low), percent(high));
}

double mean_accuracy(const ModelResults& r) { return mean_of_subsets({r.sss, r.nss}).accuracy(); }

std::string accuracy_rows(const std::vector<ModelRuns>& groups) {
  std::string table = kAccuracyTableHead;
  for (const ModelRuns& g : groups) {
    const std::string name = cell(group_name(g));
    if (const auto r = pooled_results(g)) {
      table += fmt::format("| {} | {} | {} | {} |\n", name,
                           accuracy_cell(g, r->sss.accuracy(), [](const ModelResults& m) { return m.sss.accuracy(); }),
                           accuracy_cell(g, r->nss.accuracy(), [](const ModelResults& m) { return m.nss.accuracy(); }),
                           accuracy_cell(g, mean_accuracy(*r), mean_accuracy));
    } else if (const SweepModel& m = *g.runs.front(); m.status == SweepStatus::kFailed) {
      table += fmt::format("| {} | failed: {} | | |\n", name, cell(m.failure));
    } else {
      table += fmt::format("| {} | pending | | |\n", name);
    }
  }
  return table;
}

std::string paper_rows(const std::vector<ModelRuns>& groups) {
  std::string rows;
  for (const ModelRuns& g : groups)
    if (const PaperAccuracy* p = paper_entry(kPaperTable3, g.model))
      rows += fmt::format("| {} | {:.1f} | {:.1f} | {:.1f} |\n", p->model, p->sss, p->nss, p->mean);
  return rows.empty() ? rows : kAccuracyTableHead + rows;
}

std::string runs_table(const std::vector<SweepModel>& models) {
  std::string table =
      "| Model | Config | Anchors | Status | Run | Epochs (best) | Test images SSS / NSS | Hours |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const SweepModel& m : models) {
    const bool done = m.line.status == SweepStatus::kDone;
    table += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", cell(m.line.model), cell(m.line.config),
                         m.anchors > 0 ? std::to_string(m.anchors) : "-", name_of(m.status),
                         done ? cell(m.line.run) : "", m.results ? fmt::format("{} ({})", m.epochs, m.epoch) : "",
                         m.results ? fmt::format("{} / {}", m.results->sss.images, m.results->nss.images) : "",
                         m.line.seconds ? fmt::format("{:.2f}", *m.line.seconds / 3600.0) : "-");
  }
  return table;
}

std::string paper_sweep_row(const std::array<double, 5>& means) {
  std::string row = fmt::format("| {} (paper) | Mean |", kPaperSweepModel);
  for (double v : means) row += fmt::format(" {:.1f} |", v);
  return row + "\n";
}

std::string sensitivity_sections(const std::vector<ModelRuns>& groups, const std::vector<std::string>& names) {
  std::vector<ModelResults> tables;
  std::vector<std::string> notes;
  bool paper_model = false, several_runs = false;
  for (const std::string& name : names) {
    const auto it =
        std::find_if(groups.begin(), groups.end(), [&](const ModelRuns& g) { return same_model(g.model, name); });
    if (it == groups.end()) {
      std::string known;
      for (const ModelRuns& g : groups) known += (known.empty() ? "" : ", ") + g.model;
      throw std::runtime_error(fmt::format("--sensitivity {}: no such model in the sweep (models: {})", name, known));
    }
    if (auto r = pooled_results(*it)) {
      r->model = group_name(*it);
      tables.push_back(*r);
      paper_model = paper_model || same_model(it->model, kPaperSweepModel);
      several_runs = several_runs || it->done().size() > 1;
    } else {
      notes.push_back(fmt::format("{}: {}, not in these tables.\n", it->model, name_of(it->runs.front()->status)));
    }
  }
  if (several_runs)
    notes.push_back(
        "A model of several runs: the test images of its runs pooled (the mean of the runs' accuracies).\n");
  std::string md =
      fmt::format("## Sensitivity to the angle threshold (IoU >= {:g}; the paper's Tables 4 to 7)\n\n", kIouThreshold);
  if (!tables.empty())
    md += angle_sweep_markdown(tables) + (paper_model ? paper_sweep_row(kPaperAngleSweepMean) : "") + "\n";
  md += fmt::format("## Sensitivity to the IoU threshold (angle <= {:g} deg)\n\n", kAngleThresholdDeg);
  if (!tables.empty())
    md += iou_sweep_markdown(tables) + (paper_model ? paper_sweep_row(kPaperIouSweepMean) : "") + "\n";
  for (const std::string& note : notes) md += note;
  return md;
}

struct AnchorPoint {
  int anchors;
  double sss, nss, mean;  // in %
};

// Throws std::runtime_error naming the file, and the line where one is malformed.
std::vector<SweepLine> read_sweep_tsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open (not a sweep folder?)", path));
  std::string line;
  const bool has_header = static_cast<bool>(std::getline(in, line));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (!has_header || line != kTsvHeader)
    throw std::runtime_error(
        fmt::format("{}:1: expected the header {}", path, "model<TAB>config<TAB>status<TAB>run<TAB>seconds"));
  std::vector<SweepLine> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> fields;
    for (std::string_view field : split(line, '\t')) fields.emplace_back(field);
    const auto bad = [&](const std::string& why) {
      return std::runtime_error(fmt::format("{}:{}: {}", path, number, why));
    };
    if (fields.size() != 5) throw bad(fmt::format("{} tab-separated fields, expected 5", fields.size()));
    SweepLine l;
    l.model = fields[0];
    l.config = fields[1];
    l.run = fields[3];
    if (l.model.empty()) throw bad("no model name");
    if (!is_choice<SweepStatus>(fields[2]))
      throw bad(fmt::format("status '{}', expected {}", fields[2], choice_list<SweepStatus>()));
    l.status = parse_choice<SweepStatus>(fields[2], "status");
    if (l.status == SweepStatus::kDone && l.run.empty()) throw bad("a done model without its run folder");
    if (!fields[4].empty() && fields[4] != "-") {
      double seconds = 0;
      if (!parse_number(fields[4], seconds) || !std::isfinite(seconds) || seconds < 0)
        throw bad(fmt::format("seconds '{}' is not a number >= 0", fields[4]));
      l.seconds = seconds;
    }
    out.push_back(l);
  }
  return out;
}

// Reads models.tsv and every run it names.
std::vector<SweepModel> load_sweep(const std::string& sweep_dir) {
  const fs::path dir(sweep_dir);
  std::vector<SweepModel> models;
  for (const SweepLine& line : read_sweep_tsv((dir / "models.tsv").string())) {
    SweepModel m;
    m.line = line;
    m.status = line.status;
    const fs::path config = line.config.empty() ? fs::path() : resolve(line.config, dir);
    if (line.status == SweepStatus::kDone) {
      const fs::path run = resolve(line.run, dir);
      read_run_results(m, run);
      read_anchors(m, {run / "config.yaml", config});
    } else {
      if (line.status == SweepStatus::kFailed) m.failure = line.run.empty() ? "no reason given" : line.run;
      read_anchors(m, {config});
    }
    models.push_back(m);
  }
  return models;
}

// report.md; throws std::runtime_error for a `sensitivity` name that is not in the sweep.
std::string sweep_report_markdown(const std::string& title, const std::vector<SweepModel>& models,
                                  const std::vector<std::string>& sensitivity) {
  int done = 0, failed = 0, pending = 0;
  for (const SweepModel& m : models)
    ++(m.status == SweepStatus::kDone ? done : m.status == SweepStatus::kFailed ? failed : pending);
  const std::vector<ModelRuns> groups = group_by_model(models);
  std::string md = fmt::format("# Sweep report: {}\n\n", title);
  const std::string counted =
      groups.size() == models.size()
          ? fmt::format("{} model{}", models.size(), models.size() == 1 ? "" : "s")
          : fmt::format("{} runs of {} model{}", models.size(), groups.size(), groups.size() == 1 ? "" : "s");
  md += fmt::format(
      "{}: {} done, {} failed, {} pending. Accuracy of the most confident grasp of each test image, "
      "correct within {:g} deg and at IoU >= {:g} of some label (docs/method.md §5).{}\n\n",
      counted, done, failed, pending, kAngleThresholdDeg, kIouThreshold,
      groups.size() == models.size()
          ? ""
          : " A model of several runs (seeds): the mean over its done runs, their lowest and highest in brackets.");
  md += "## Accuracy (the paper's Table 3)\n\n" + accuracy_rows(groups) + "\n";
  const std::string paper = paper_rows(groups);
  if (!paper.empty()) md += "The paper's Table 3 for the models of this sweep that it reports:\n\n" + paper + "\n";
  md += fmt::format("## Accuracy against the number of anchors\n\n![Accuracy against the number of anchors]({})\n\n",
                    kChartFile);
  md += "## Runs\n\n" + runs_table(models);
  if (!sensitivity.empty()) md += "\n" + sensitivity_sections(groups, sensitivity);
  return md;
}

// One 640x420 panel of mean, SSS and NSS accuracy against anchors when the done models are of one
// architecture; else three such panels side by side (mean, SSS, NSS) with one series per architecture.
cv::Mat accuracy_vs_anchors_chart(const std::vector<SweepModel>& models) {
  std::map<Architecture, std::vector<AnchorPoint>> points;
  for (const ModelRuns& g : group_by_model(models)) {
    const SweepModel& m = *g.runs.front();
    const auto r = pooled_results(g);
    if (!r || !m.architecture || m.anchors <= 0) continue;
    points[*m.architecture].push_back(
        {m.anchors, 100 * r->sss.accuracy(), 100 * r->nss.accuracy(), 100 * mean_accuracy(*r)});
  }
  for (auto& [architecture, list] : points)
    std::stable_sort(list.begin(), list.end(),
                     [](const AnchorPoint& a, const AnchorPoint& b) { return a.anchors < b.anchors; });
  const auto column = [](const std::vector<AnchorPoint>& list, double AnchorPoint::*field) {
    std::vector<double> x, y;
    for (const AnchorPoint& p : list) x.push_back(p.anchors), y.push_back(p.*field);
    return std::pair{x, y};
  };
  const cv::Size panel(640, 420);
  if (points.size() <= 1) {
    LineChart chart{"Accuracy against anchors", "anchors", "accuracy (%)", {}, {}};
    if (!points.empty()) {
      chart.title = std::string(style_of(points.begin()->first).name) + ": accuracy against anchors";
      const auto& list = points.begin()->second;
      for (const auto& [label, field, colour] : {std::tuple{"mean", &AnchorPoint::mean, cv::Scalar(40, 40, 40)},
                                                 std::tuple{"SSS", &AnchorPoint::sss, cv::Scalar(200, 120, 0)},
                                                 std::tuple{"NSS", &AnchorPoint::nss, cv::Scalar(0, 0, 200)}}) {
        auto [x, y] = column(list, field);
        chart.series.push_back({label, y, colour, x});
      }
    }
    return draw_line_chart(chart, panel);
  }
  std::vector<cv::Mat> panels;
  for (const auto& [label, field] : {std::pair{"Mean", &AnchorPoint::mean}, std::pair{"SSS", &AnchorPoint::sss},
                                     std::pair{"NSS", &AnchorPoint::nss}}) {
    LineChart chart{fmt::format("{} accuracy against anchors", label), "anchors", "accuracy (%)", {}, {}};
    for (Architecture a : kPaperArchitectureOrder) {
      const auto it = points.find(a);
      if (it == points.end()) continue;
      auto [x, y] = column(it->second, field);
      const ArchitectureStyle style = style_of(a);
      chart.series.push_back({style.name, y, style.colour, x});
    }
    panels.push_back(draw_line_chart(chart, panel));
  }
  cv::Mat image;
  cv::hconcat(panels, image);
  return image;
}

}  // namespace

std::vector<SweepModel> write_sweep_report(const std::string& sweep_dir, const std::vector<std::string>& sensitivity) {
  const auto models = load_sweep(sweep_dir);
  fs::path name = fs::absolute(sweep_dir).lexically_normal();
  if (!name.has_filename()) name = name.parent_path();  // "runs/sweep/" ends in an empty name
  const std::string md = sweep_report_markdown(name.filename().string(), models, sensitivity);
  write_image((fs::path(sweep_dir) / kChartFile).string(), accuracy_vs_anchors_chart(models));
  write_file_atomically((fs::path(sweep_dir) / "report.md").string(), md);
  return models;
}

}  // namespace ragrasp
