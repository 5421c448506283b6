// Planted for dependency_rule_checker: OpenCV on the engine side.
#include <Eigen/Core>
#include <opencv2/core.hpp>
