#pragma once
// What this build is and where its files are: the version (CMake's project version plus the git
// description of the checkout it was built from) and the documentation and example directories.
// The values are CMake's (cmake/NfBuildInfo.cmake), compiled into build_info.cpp alone, so that
// --version, the package, About and every campaign's provenance say the same thing
// (docs/install.md "One version").
#include <string>
#include <string_view>

namespace nf::bench {

/// CMake's project version, "0.1.0".
std::string_view projectVersion();
/// The version everything shows and the package carries: the project version, plus
/// "+git.<describe>" when built from a git checkout ("0.1.0+git.90af7bf", "+git.90af7bf.dirty").
std::string_view version();
/// Where the documentation is: the source tree in a developer build, /usr/share/doc/nfbench in
/// the package. It holds README.md and docs/.
std::string_view docRoot();
/// Where the example plans, parameter files and IMU profiles are (source examples/, or
/// /usr/share/nfbench/examples).
std::string_view examplesDir();
/// Where the turntable register profiles are (hal/modbus/profiles, or
/// /usr/share/nfbench/register-profiles).
std::string_view registerProfilesDir();

/// A document reference as the code cites it, "docs/campaign-plan.md", as the path of that page on
/// this system. The literal stays in the code so scripts/check-doc-refs.sh checks it.
std::string docRef(std::string_view ref);

/// The campaign plan a user named: `given` itself when such a file exists; else, when it is a bare
/// name, examplesDir()/NAME, NAME-campaign.json or NAME.json, the first that exists. Throws a
/// one-line std::runtime_error naming `option` and every place looked at when none does.
std::string findCampaignPlan(const std::string& given, std::string_view option = "--campaign");

}  // namespace nf::bench
