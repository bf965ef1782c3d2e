#pragma once
// `foamjam analyze`: a readable summary of an output file.
#include <string>
#include <vector>

namespace foamjam {

// Prints the summary to stdout; returns the exit status (InputError on a
// file that is not a foamjam output).
int analyze_file(const std::string& path);

// Several files: each summary, then the across-run analyses: the linear
// fit of F_d^u against alpha over unjam files, and the mean centreline
// velocity (middle x') against F_d/F_d^u over run files whose alpha has an
// F_d^u (the data collapse).
// collapse_per_seed: divide each run's F_d by the F_d^u of its own seed
// (same alpha; runs whose seed has none are left out) instead of the mean
// over the seeds.
int analyze_files(const std::vector<std::string>& paths, bool collapse_per_seed = false);

// A sweep's summary CSV as the aligned table `sweep` and `analyze` print:
// every column that holds a value in some row (the error column aside:
// failures are printed after it), nothing cut. A numeric cell prints as
// table_cell gives it: an integer as written, any other number with six
// significant digits (%.6g), an empty cell as "-", text as written.
std::string summary_table(const std::string& csv);
std::string table_cell(const std::string& csv_value);

// Recompute the power spectrum of a stored observable over the measured
// window (t > run.transient) and print its peak, or the whole table as CSV.
int recompute_spectrum(const std::string& path, const std::string& observable, const std::string& window, bool csv);

}  // namespace foamjam
