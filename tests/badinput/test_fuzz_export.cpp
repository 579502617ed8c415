// Seeded fuzzing of an export's metadata as nb_infer reads it (infer/export_metadata.h): every mutation is
// refused with nb::Error or gives settings inside the training config's ranges.
#include <cmath>

#include "badinput/fixtures.h"
#include "badinput/fuzz.h"
#include "infer/export_metadata.h"
#include "nb/base/error.h"

namespace nb::test {
namespace {

// Metadata as nb_export writes it (train/model_export.cpp), the keys nb_infer reads, one per line.
const char* const kMetadata = R"({
  "format": "neuralbundler-model-1",
  "export_id": "20261222-090000-1234",
  "training_config": {
    "data": {"left_camera": 2},
    "loss": {
      "ssim_weight": 0.85,
      "min_reprojection": false,
      "automask": false
    },
    "refine": {
      "method": "direct",
      "levels": [2, 0],
      "iterations": 10,
      "brightness": true,
      "translation_step": 0.03,
      "rotation_step": 0.001
    }
  }
})";

TEST(BadInputFuzz, ExportMetadata) {
  const int accepted = fuzz("export_metadata", kMetadata, [](const std::string& path) {
    const ExportSettings s = read_export_settings(read_text(path), path);
    ASSERT_TRUE(s.left_camera >= 0 && s.left_camera <= 3);
    ASSERT_TRUE(s.refine.method == "direct" || s.refine.method == "adam");
    for (const int level : s.refine.levels) ASSERT_TRUE(level >= 0 && level <= RefinementLimits::max_level);
    ASSERT_TRUE(s.refine.iterations >= 0 && s.refine.iterations <= RefinementLimits::max_iterations);
    for (const double step : {s.refine.translation_step, s.refine.rotation_step})
      ASSERT_TRUE(std::isfinite(step) && step > 0);
    ASSERT_TRUE(s.photometric.ssim_weight >= 0 && s.photometric.ssim_weight <= 1);
  });
  EXPECT_GT(accepted, 0);
}

TEST(BadInputFuzz, ExportMetadataThatIsNotJsonIsNamed) {
  try {
    read_export_settings("{\"format\": ", "M/pose_net.pt");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("M/pose_net.pt: metadata is not a JSON object"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace nb::test
