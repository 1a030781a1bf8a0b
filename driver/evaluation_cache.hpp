#pragma once
// The evaluation cache: one file per evaluated run, so that a calibration (or any batch of
// run_evaluations) that was killed resumes without repeating a finished run.
//
// Key: the evaluator's name, the thread count, the build (version and git hash: another engine
// may compute other numbers) and the full scene text of the run, written out as text. The file
// is
//     CACHE_DIR/eval-<16 hex digits of the key's hash>.json
// holding the key (compared on reading: a hash collision is a miss, never a wrong result), the
// observables (JSON numbers round-trip doubles exactly) and the run's wall time. It is written
// by the rank that ran the evaluation, under a temporary name and renamed (io/atomic_file.hpp),
// so a killed run leaves either the whole file or none. A file that cannot be read is a miss.
// Who may write a CACHE_DIR: one calibration at a time (it holds the DirectoryLock of its
// output directory); the ranks of that calibration write distinct files.
#include <filesystem>
#include <optional>
#include <string>

#include "driver/evaluation.hpp"

namespace thixodem::driver {

std::string evaluation_cache_key(const EvaluationJob& job);
std::filesystem::path evaluation_cache_file(const std::filesystem::path& cache_dir, const std::string& key);
std::optional<EvaluationRecord> read_cached_evaluation(const std::filesystem::path& file, const std::string& key);
void store_evaluation(const std::filesystem::path& file, const std::string& key, const EvaluationRecord& record);
// Removes temporaries of cache files left by killed runs (call holding the directory's lock).
std::size_t remove_stale_cache_temporaries(const std::filesystem::path& cache_dir);

}  // namespace thixodem::driver
