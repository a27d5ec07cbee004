#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace percas::annotators::identity {

// Marks a pair that must not be assigned.
inline constexpr double kForbidden = std::numeric_limits<double>::infinity();

// Minimum-cost assignment of rows to columns (Hungarian method, O(n²m)):
// returns the column of each row, every row assigned to a distinct column.
// Needs rows <= cols and, for every row, a finite way to assign all rows;
// throws std::invalid_argument otherwise.
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost);

}  // namespace percas::annotators::identity
