#include "datasets/synthetic_set.h"

#include <omp.h>

#include <algorithm>
#include <exception>
#include <iterator>
#include <set>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "datasets/label_io.h"
#include "datasets/nbmod_reader.h"

namespace ragrasp {

std::string synthetic_source(const SynthOptions& synth) {
  return fmt::format("synthetic (seed {}: {} SSS, {} NSS, {} MOS)", synth.seed, synth.sss, synth.nss, synth.mos);
}

PrepareResult prepare_synthetic(const SynthOptions& synth, const std::string& out_root, const PrepareOptions& options) {
  check_prepare_options(options);
  const std::vector<std::string> subsets = nbmod_subset_folders(options.subsets);
  // The subsets listed, in their order (stems are in file order within each), as a raw tree's scan lists them.
  const std::vector<SynthImage> all = synth_images(synth);
  std::vector<SynthImage> images;
  for (const std::string& subset : subsets)
    std::copy_if(all.begin(), all.end(), std::back_inserter(images),
                 [&](const SynthImage& i) { return synth_subset_folder(i.subset) == subset; });
  const long n = static_cast<long>(images.size());
  NbmodScan scan;
  scan.samples.resize(n);
  std::set<std::string> with_depth;
  for (long i = 0; i < n; ++i) {
    scan.samples[i].subset = synth_subset_folder(images[i].subset);
    scan.samples[i].stem = images[i].stem;
    with_depth.insert(scan.samples[i].subset);
  }
  scan.report.kept = scan.samples.size();
  const Split split = split_samples(scan.samples, subsets, options);
  create_prepared_folders(out_root, subsets, with_depth);

  // Each iteration writes only its own files and its own slots: the output does not depend on the schedule.
  std::vector<std::vector<Grasp>> model_grasps(n);
  std::vector<std::string> errors(n);
  const int threads = synth.threads > 0 ? synth.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    try {
      const SynthScene scene = render_scene(images[i].subset, images[i].index, synth.seed);
      NbmodSample& s = scan.samples[i];
      s.image_size = ImageSize{scene.rgb.cols, scene.rgb.rows};
      // Through the label file's text, as a raw tree's scan would read it ("{}" reads back exactly).
      XmlLabels labels = parse_xml_labels(format_xml_labels(synth_labels(scene, s.stem), s.stem), s.stem);
      s.grasps = std::move(labels.grasps);
      s.centre_offsets = std::move(labels.centre_offsets);
      s.object_ids = std::move(labels.object_ids);
      // The generator keeps every label inside its image; a problem here is a bug in it, not bad data.
      if (const std::vector<std::string> problems = grasp_problems(s.grasps, s.image_size); !problems.empty())
        throw std::runtime_error(fmt::format("{}/{}: the scene's labels are bad: {}", s.subset, s.stem, problems[0]));
      SampleImages decoded;
      cv::cvtColor(scene.rgb, decoded.image, cv::COLOR_RGB2BGR);
      decoded.depth = scene.depth;
      model_grasps[i] = prepare_sample(s, decoded, out_root, options.input_size);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw std::runtime_error(fmt::format("{} -> {}: {}", synthetic_source(synth), out_root, e));

  return finish_prepared_set(std::move(scan), split, model_grasps, synthetic_source(synth),
                             name_of(GraspSetFormat::kNbmod), out_root, options);
}

}  // namespace ragrasp
