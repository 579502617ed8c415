// Direct photometric alignment (nb/refine/direct_alignment.h): the residual's Jacobian against numerical
// derivatives, the motion of a rendered textured plane (with an exposure change), and real KITTI frames
// aligned under a stereo depth against the real ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

#include "nb/data/kitti_sequence.h"
#include "nb/geometry/so3.h"
#include "nb/refine/direct_alignment.h"
#include "support/numerical_jacobian.h"
#include "support/test_data.h"

namespace {

using Vec8 = Eigen::Matrix<double, 8, 1>;

// A plane-textured image: smooth sum of sines (alignment test) at (w, h).
float texture(double x, double y) {
  return static_cast<float>(0.5 + 0.2 * std::sin(0.9 * x + 0.3 * y) + 0.15 * std::sin(0.4 * y - 1.3 * x) +
                            0.1 * std::cos(2.1 * x + 1.7 * y));
}

// The view of the plane z = depth (in the reference camera) from camera T_cam_ref, the texture painted on the
// plane's (x, y) coordinates (metres), exposure gain * I + offset.
cv::Mat render_plane(const Eigen::Matrix3d& K, const nb::Pose& T_cam_ref, double depth, int w, int h, double gain = 1,
                     double offset = 0) {
  cv::Mat img(h, w, CV_32F);
  const nb::Pose T_ref_cam = T_cam_ref.inverse();
  const Eigen::Matrix3d K_inv = K.inverse();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // Ray of pixel (u, v) in the reference frame, cut with z = depth.
      const Eigen::Vector3d o = T_ref_cam.translation(), d = T_ref_cam.linear() * (K_inv * Eigen::Vector3d(u, v, 1));
      const double s = (depth - o.z()) / d.z();
      const Eigen::Vector3d X = o + s * d;
      img.at<float>(v, u) = static_cast<float>(gain * texture(4 * X.x(), 4 * X.y()) + offset);
    }
  return img;
}

Eigen::Matrix3d small_camera() {
  Eigen::Matrix3d K;
  K << 120, 0, 63.5, 0, 120, 31.5, 0, 0, 1;
  return K;
}

nb::Pose motion() {
  nb::Vec6 xi;
  xi << 0.12, -0.03, 0.4, 0.01, -0.02, 0.015;  // metres, radians
  return nb::se3::exp(xi);
}

}  // namespace

// On an image that is linear in (u, v) the bilinear sample and the central-difference gradient are exact, so
// the analytic Jacobian (projection, rotation, gain and offset) must match the numerical one to rounding.
TEST(DirectAlignment, ResidualJacobianMatchesNumericalDerivatives) {
  const int w = 80, h = 60;
  cv::Mat I(h, w, CV_32F);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) I.at<float>(v, u) = static_cast<float>(0.1 + 0.004 * u + 0.007 * v);
  const nb::ImagePyramid p = nb::image_pyramid(I, 1);
  const Eigen::Matrix3d K = small_camera();
  const nb::Pose T = motion();
  const double a = 0.2, b = -0.05;
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(0.3, -0.2, 3.0), Eigen::Vector3d(-0.5, 0.1, 2.0)}) {
    nb::PhotometricResidual pr;
    ASSERT_TRUE(nb::photometric_residual(X, 0.3, T, a, b, p.intensity[0], p.grad_x[0], p.grad_y[0], K, pr));
    const auto f = [&](const Vec8& d) {
      nb::PhotometricResidual q;
      EXPECT_TRUE(nb::photometric_residual(X, 0.3, nb::se3::exp(d.head<6>()) * T, a + d[6], b + d[7], p.intensity[0],
                                           p.grad_x[0], p.grad_y[0], K, q));
      return Eigen::Matrix<double, 1, 1>(q.r);
    };
    const Eigen::Matrix<double, 1, 8> numerical = nb::test::numerical_jacobian<8>(f, 1e-6);
    EXPECT_LT((numerical.transpose() - pr.J).norm(), 2e-5 * (1 + pr.J.norm())) << numerical << "\n" << pr.J.transpose();
  }
}

TEST(DirectAlignment, PointsBehindOrOutsideTheTargetAreNotResiduals) {
  const cv::Mat I(20, 20, CV_32F, cv::Scalar(0.5f));
  const nb::ImagePyramid p = nb::image_pyramid(I, 1);
  nb::PhotometricResidual pr;
  EXPECT_FALSE(nb::photometric_residual({0, 0, -1}, 0.5, nb::Pose::Identity(), 0, 0, p.intensity[0], p.grad_x[0],
                                        p.grad_y[0], small_camera(), pr));
  EXPECT_FALSE(nb::photometric_residual({5, 0, 1}, 0.5, nb::Pose::Identity(), 0, 0, p.intensity[0], p.grad_x[0],
                                        p.grad_y[0], small_camera(), pr));
}

// A textured plane 4 m ahead seen from a camera moved by 0.42 m and ~1.5 deg: from the identity (the
// motion a pose net that saw nothing would give) to the rendered motion, also through an exposure change
// when the brightness is modelled.
TEST(DirectAlignment, RecoversTheMotionOfARenderedPlaneThroughAnExposureChange) {
  const int w = 128, h = 64;
  const Eigen::Matrix3d K = small_camera();
  const nb::Pose truth = motion();
  const cv::Mat ref = render_plane(K, nb::Pose::Identity(), 4.0, w, h);
  const std::vector<cv::Mat> depth = nb::depth_pyramid(cv::Mat(h, w, CV_32F, cv::Scalar(4.0f)), 4);
  nb::DirectAlignmentOptions o;
  o.levels = {3, 2, 1, 0};
  o.iterations = 30;
  const auto error = [&](const cv::Mat& target, bool brightness) {
    o.brightness = brightness;
    const nb::AlignmentResult r =
        nb::align_frames(nb::image_pyramid(ref, 4), depth, nb::image_pyramid(target, 4), K, nb::Pose::Identity(), o);
    const nb::Pose e = r.T_target_ref.inverse() * truth;
    return std::pair{e.translation().norm(), nb::so3::angle(e.linear())};
  };
  const cv::Mat same = render_plane(K, truth, 4.0, w, h);
  const cv::Mat brighter = render_plane(K, truth, 4.0, w, h, 1.3, 0.05);
  for (const auto& [target, brightness] : {std::pair{same, false}, std::pair{same, true}, std::pair{brighter, true}}) {
    const auto [t, r] = error(target, brightness);
    EXPECT_LT(t, 0.01) << "brightness " << brightness;  // of 0.42 m
    EXPECT_LT(r, 1e-3) << "brightness " << brightness;
  }
  // Without the brightness model the exposure change moves the estimate.
  EXPECT_GT(error(brighter, false).first, 0.02);
}

TEST(DirectAlignment, DepthPyramidAveragesInverseDepthOfKnownPixels) {
  cv::Mat d = (cv::Mat_<float>(2, 4) << 1, 2, 0, 4, 1, 2, NAN, 4);
  const std::vector<cv::Mat> p = nb::depth_pyramid(d, 2);
  ASSERT_EQ(p[1].size(), cv::Size(2, 1));
  EXPECT_NEAR(p[1].at<float>(0, 0), 1 / ((1 + 0.5 + 1 + 0.5) / 4.0), 1e-5);  // 4/3 m
  EXPECT_NEAR(p[1].at<float>(0, 1), 4.0, 1e-5);                              // the unknown two left out
}

// The first check on real images: KITTI 00's grey frames 1-5 aligned to frame 0 under OpenCV's semi-global
// stereo depth of frame 0 (grey pair, the real calibration), each started at the constant-velocity
// prediction of the previous ones (frame 1 from rest). Two references: ORB matches + PnP RANSAC under the
// same depth (an independent, feature-based estimate), and the real ground truth. Measured: within 0.5-4.3 cm
// of the PnP estimate, but both travel 0.79-0.82 of the ground truth's 0.86 m a frame, 1.3 deg off its heading
// (README, real frames): the frames are "very likely" 00's first (shared/data/kitti/MANIFEST.md), not surely.
TEST(DirectAlignment, AlignsRealKittiFramesUnderStereoDepth) {
  NB_REQUIRE_SHARED_DATA();
  const nb::KittiSequence seq(nb::test::shared_data("kitti"), "00");
  const auto grey = [&](size_t k) {
    cv::Mat f;
    seq.image(0, k, false).convertTo(f, CV_32F, 1.0 / 255);
    return f;
  };
  const cv::Mat left = seq.image(0, 0, false), right = seq.image(1, 0, false);
  const auto sgbm =
      cv::StereoSGBM::create(0, 128, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2, cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat disparity16;
  sgbm->compute(left, right, disparity16);
  const Eigen::Matrix3d K = seq.camera(0).K();
  const double baseline = seq.calib().baseline(0, 1);
  cv::Mat depth(left.size(), CV_32F, cv::Scalar(0.0f));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const double disparity = disparity16.at<short>(v, u) / 16.0;
      if (disparity > 1) depth.at<float>(v, u) = static_cast<float>(K(0, 0) * baseline / disparity);
    }
  // The feature-based reference: frame 0's ORB points lifted with the stereo depth, PnP into frame k.
  const auto orb = cv::ORB::create(3000);
  std::vector<cv::KeyPoint> keys0;
  cv::Mat desc0;
  orb->detectAndCompute(left, cv::noArray(), keys0, desc0);
  const cv::Mat K_cv = (cv::Mat_<double>(3, 3) << K(0, 0), 0, K(0, 2), 0, K(1, 1), K(1, 2), 0, 0, 1);
  const auto pnp = [&](size_t k) {
    std::vector<cv::KeyPoint> keys;
    cv::Mat desc;
    orb->detectAndCompute(seq.image(0, k, false), cv::noArray(), keys, desc);
    std::vector<cv::DMatch> matches;
    cv::BFMatcher(cv::NORM_HAMMING, true).match(desc0, desc, matches);
    std::vector<cv::Point3f> X;
    std::vector<cv::Point2f> x;
    for (const cv::DMatch& m : matches) {
      const cv::Point2f p = keys0[static_cast<size_t>(m.queryIdx)].pt;
      const float z = depth.at<float>(cvRound(p.y), cvRound(p.x));
      if (z <= 0) continue;
      const Eigen::Vector3d P = z * (K.inverse() * Eigen::Vector3d(p.x, p.y, 1));
      X.emplace_back(P.x(), P.y(), P.z());
      x.push_back(keys[static_cast<size_t>(m.trainIdx)].pt);
    }
    cv::Mat rvec, tvec, R;
    cv::solvePnPRansac(X, x, K_cv, cv::noArray(), rvec, tvec, false, 200, 2.0f, 0.99);
    cv::Rodrigues(rvec, R);
    nb::Pose T = nb::Pose::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
      T.translation()[r] = tvec.at<double>(r);
    }
    return T;
  };
  nb::DirectAlignmentOptions o;
  o.levels = {4, 3, 2, 1, 0};
  o.iterations = 30;
  const nb::ImagePyramid ref = nb::image_pyramid(grey(0), 5);
  const std::vector<cv::Mat> ref_depth = nb::depth_pyramid(depth, 5);
  std::vector<nb::Pose> T_k_0{nb::Pose::Identity()};
  for (size_t k = 1; k <= 5; ++k) {
    const nb::Pose step = k == 1 ? nb::Pose::Identity() : T_k_0[k - 1] * T_k_0[k - 2].inverse();
    T_k_0.push_back(
        nb::align_frames(ref, ref_depth, nb::image_pyramid(grey(k), 5), K, step * T_k_0[k - 1], o).T_target_ref);
    const nb::Pose truth = seq.poses()[k].inverse() * seq.poses()[0];
    const nb::Pose feature_based = pnp(k);
    const nb::Pose e_pnp = T_k_0[k].inverse() * feature_based, e_gt = T_k_0[k].inverse() * truth;
    const double deg = 180 / M_PI;
    std::cout << "frame " << k << ": direct " << T_k_0[k].translation().norm() << " m, PnP "
              << feature_based.translation().norm() << " m, ground truth " << truth.translation().norm()
              << " m; against PnP " << e_pnp.translation().norm() << " m " << nb::so3::angle(e_pnp.linear()) * deg
              << " deg, against the ground truth " << e_gt.translation().norm() << " m "
              << nb::so3::angle(e_gt.linear()) * deg << " deg\n";
    // Measured 0.5-4.3 cm (2.3 % of frame 1's 0.67 m, 1.2 % of frame 5's 3.5 m) and 0.01-0.11 deg.
    EXPECT_LT(e_pnp.translation().norm(), 0.03 + 0.01 * feature_based.translation().norm()) << "frame " << k;
    EXPECT_LT(nb::so3::angle(e_pnp.linear()) * deg, 0.2) << "frame " << k;
    // The ground truth as measured: 22 % of the distance, 0.2-0.6 deg.
    EXPECT_LT(e_gt.translation().norm(), 0.25 * truth.translation().norm()) << "frame " << k;
    EXPECT_LT(nb::so3::angle(e_gt.linear()) * deg, 0.25 + 0.1 * static_cast<double>(k)) << "frame " << k;
  }
}
