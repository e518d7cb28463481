#pragma once
// ApolloCar3D's semantic car keypoints: the count every keypoint table, landmark table and reprojection
// term is sized by (their names and left/right pairs: docs/landmarks.md).
namespace shape {

constexpr int kNumCarKeypoints = 66;

}  // namespace shape
