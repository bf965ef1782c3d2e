#pragma once
// `foamjam analyze`: a readable summary of an output file.
#include <string>

namespace foamjam {

// Prints the summary to stdout; returns the exit status (InputError on a
// file that is not a foamjam output).
int analyze_file(const std::string& path);

}  // namespace foamjam
