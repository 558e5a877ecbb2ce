// Internal: the two format readers behind LoadRecordingFromString.
#pragma once

#include <string>

#include "curb/data/recording.hpp"

namespace curb::data_internal {

/// Parses NGSIM text (see recording.hpp); `path` names the file in errors.
Result<Recording> ParseNgsimText(const std::string& content, const std::string& path, const LoadOptions& options);

/// Parses a CommonRoad 2020a scenario (see recording.hpp).
Result<Recording> ParseCommonRoadXml(const std::string& content, const std::string& path,
                                     const LoadOptions& options);

/// Fills Frenet coordinates of every sample from recording.road.
void ComputeFrenet(Recording& recording);

}  // namespace curb::data_internal
