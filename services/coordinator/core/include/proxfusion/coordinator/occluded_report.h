#pragma once
// The outputs of the occluded search apart from the robot: the console table (per scene and over
// all) and one picture per search, the container from above. Frames: base (z up); units m
// unless a name says otherwise.
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

/// The occluded search's table, one row over every search then one per scene.
std::string format_occluded_table(const pb::OccludedSearchReport& report);

/// The container from above (base x up, y left): the true inner walls (grey), the region searched
/// (blue), `finger_points` (the search's proximity points, base frame; lilac), the descents as
/// marks coloured by kind (green: bottom, red: false bottom, orange: inner-sensor detection, blue:
/// outline probe), the true objects outlined in green and the reported ones in purple (red when a
/// false detection), with their labels. Throws std::runtime_error when it cannot write `path`.
void draw_occluded_search(const pb::OccludedSearchRecord& record, const std::vector<Vector3>& finger_points,
                          const std::string& path);

}  // namespace proxfusion::coordinator
