// ragrasp similarity: the representation study. The flattened features of one layer for every image of a
// folder, and for each query image the most and least similar of them by cosine similarity, as a contact
// sheet and a CSV.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "ragrasp/analysis/contact_sheet.h"
#include "ragrasp/analysis/feature_similarity.h"
#include "ragrasp/analysis/layer_probe.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/files.h"
#include "ragrasp/io/image_folder.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct SimilarityArgs {
  std::string config, weights, images, out;
  // The backbone's last stage: the representation that all three heads start from.
  std::string layer = "backbone.layer_5";
  std::vector<std::string> queries;
  int top = 5;
  DeviceFlags runtime;
};

std::vector<float> features(LayerProbe& probe, const cv::Mat& image, const std::string& layer) {
  const auto flat = probe.run(image, layer).activation.flatten().contiguous();
  return std::vector<float>(flat.data_ptr<float>(), flat.data_ptr<float>() + flat.numel());
}

SheetTile tile(const std::string& path, const std::string& note) {
  return {read_image(path), fs::path(path).filename().string(), note};
}

void run(const SimilarityArgs& args) {
  check_output_folder({"--out", args.out},
                      {{"config", args.config}, {"--weights", args.weights}, {"--images", args.images}});
  LayerProbe probe(load_config(args.config), args.weights, args.runtime.apply());
  const std::vector<std::string> candidates = image_files(args.images);
  std::vector<std::vector<float>> query_features;
  for (const std::string& q : args.queries) query_features.push_back(features(probe, read_image(q), args.layer));

  // One candidate at a time against every query: memory for the queries' features only.
  std::vector<std::vector<Similarity>> scores(args.queries.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto f = features(probe, read_image(candidates[i]), args.layer);
    for (std::size_t q = 0; q < args.queries.size(); ++q)
      if (!fs::equivalent(candidates[i], args.queries[q]))
        scores[q].push_back({i, cosine_similarity(query_features[q], f)});
  }

  fs::create_directories(args.out);
  std::string csv = std::string(kSimilarityCsvHeader) + "\n";
  for (std::size_t q = 0; q < args.queries.size(); ++q) {
    const std::string& query = args.queries[q];
    const auto ranked = rank_by_similarity(scores[q]);
    csv += similarity_csv_rows(query, ranked, candidates);
    const std::size_t n = std::min<std::size_t>(args.top, ranked.size());
    std::vector<SheetTile> most, least;
    for (std::size_t r = 0; r < n; ++r) {
      most.push_back(tile(candidates[ranked[r].index], fmt::format("cos {:.4f}", ranked[r].cosine)));
      const Similarity& low = ranked[ranked.size() - 1 - r];
      least.push_back(tile(candidates[low.index], fmt::format("cos {:.4f}", low.cosine)));
    }
    const std::string title = fmt::format("{}: cosine similarity of {} over {} images",
                                          fs::path(query).filename().string(), args.layer, ranked.size());
    // The query's index keeps two queries of the same name apart.
    const std::string png =
        (fs::path(args.out) / fmt::format("{}-{}_similar.png", q + 1, fs::path(query).stem().string())).string();
    write_image(png, draw_contact_sheet(title, tile(query, "query"), most, least));
    std::cout << fmt::format("{}: most similar {} ({:.4f}), least {} ({:.4f}) -> {}\n", query,
                             ranked.empty() ? "-" : fs::path(candidates[ranked.front().index]).filename().string(),
                             ranked.empty() ? 0.0 : ranked.front().cosine,
                             ranked.empty() ? "-" : fs::path(candidates[ranked.back().index]).filename().string(),
                             ranked.empty() ? 0.0 : ranked.back().cosine, png);
  }
  const std::string csv_path = (fs::path(args.out) / "similarity.csv").string();
  write_file_atomically(csv_path, csv);
  std::cout << "scores: " << csv_path << "\n";
}

}  // namespace

void add_similarity_command(CLI::App& app) {
  auto args = std::make_shared<SimilarityArgs>();
  auto* cmd =
      app.add_subcommand("similarity", "Images of a folder ranked by the cosine similarity of a layer's features");
  cmd->add_option("config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "ragrasp checkpoint or the authors' .pth")->required();
  cmd->add_option("--images", args->images, "Folder of the images to rank")->required();
  cmd->add_option("--query", args->queries, "Query images")->required();
  cmd->add_option("--layer", args->layer, "The layer (see ragrasp explain --list-layers)")->capture_default_str();
  cmd->add_option("--top", args->top, "The N most and N least similar on each sheet (>= 1)")
      ->check(at_least(1))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Folder for the sheets and similarity.csv")->required();
  args->runtime.add_to(cmd);
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
