// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Running the chain over frames: the frame list, missing frames, parallel frames on OIIO's pool
// (in order, one at a time, with --strict), ordered stdout, progress on a terminal, the summary
// and the exit code.
#include "cli.h"

#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/timer.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <unistd.h>

namespace fs = std::filesystem;

namespace idmatte::cli {

namespace {

enum class Outcome { NotRun, Ok, Skipped, Failed };

struct FrameRecord {
    Outcome outcome = Outcome::NotRun;
    ErrorKind error = ErrorKind::Input;  ///< when Failed
    int status = 0;
    std::string out;
    bool done = false;
};

// Everything the frame tasks share, behind one mutex: stderr lines, ordered stdout, progress.
class Reporter {
public:
    Reporter(const Options& o, size_t total, bool batch)
        : m_opt(o), m_total(total), m_records(total)
    {
        m_progress = batch && o.verbosity > 0 && isatty(2) && total > 1;
    }

    void error(const std::string& message)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        clear_progress();
        std::fprintf(stderr, "idmatte: error: %s\n", one_line(message).c_str());
    }

    void finish(size_t index, FrameRecord record, const FrameState& st)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        clear_progress();
        if (m_opt.verbosity > 0)
            for (const std::string& w : st.warnings)
                std::fprintf(stderr, "idmatte: warning: %s\n", one_line(w).c_str());
        if (m_opt.verbosity > 1)
            for (const std::string& w : st.written)
                std::fprintf(stderr, "idmatte: wrote %s\n", w.c_str());
        record.done = true;
        m_records[index] = std::move(record);
        ++m_done;
        // stdout in frame order, whatever order the frames finish in.
        while (m_next < m_total && m_records[m_next].done) {
            std::fputs(m_records[m_next].out.c_str(), stdout);
            m_records[m_next].out.clear();
            ++m_next;
        }
        std::fflush(stdout);
        show_progress();
    }

    void end()
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        clear_progress();
        for (; m_next < m_total; ++m_next)
            std::fputs(m_records[m_next].out.c_str(), stdout);
        std::fflush(stdout);
    }

    const std::vector<FrameRecord>& records() const { return m_records; }
    double elapsed() const { return m_timer(); }

private:
    void clear_progress()
    {
        if (m_progress && m_shown) {
            std::fputs("\r\033[K", stderr);
            m_shown = false;
        }
    }
    void show_progress()
    {
        if (!m_progress)
            return;
        const double t = m_timer();
        const double rate = t > 0 ? double(m_done) / t : 0.0;
        const double eta = rate > 0 ? double(m_total - m_done) / rate : 0.0;
        std::fprintf(stderr, "\r%zu/%zu frames, %.2f frames/s, ETA %d:%02d", m_done, m_total, rate,
                     int(eta) / 60, int(eta) % 60);
        std::fflush(stderr);
        m_shown = true;
    }

    const Options& m_opt;
    size_t m_total;
    bool m_progress = false, m_shown = false;
    std::mutex m_mutex;
    std::vector<FrameRecord> m_records;
    size_t m_done = 0, m_next = 0;
    OIIO::Timer m_timer;
};

// Whether every output of this frame exists already (--skip-existing). Outputs whose names are
// not known up front (split decrypts, renders' sibling files) never count as existing.
bool outputs_exist(const std::vector<Step>& chain, int frame)
{
    bool any = false;
    for (const Step& s : chain) {
        if (s.name != "-o")
            continue;
        if (s.text_value == "split")
            return false;
        std::error_code ec;  // a folder we may not read: not skipped, the frame runs and says why
        if (!fs::exists(s.path.at(frame), ec))
            return false;
        any = true;
    }
    return any;
}

// -n: what each frame would read and write, and what would be left alone; nothing is opened.
void print_dry_run(const CommandLine& cl, const std::vector<int>& frames, bool batch)
{
    const Options& o = cl.options;
    std::string text = "idmatte: dry run: nothing is read or written\n";
    for (const int frame : frames) {
        const std::string indent = batch ? "  " : "";
        if (batch)
            text += "frame " + std::to_string(frame) + ":\n";
        if (o.skip_existing && batch && outputs_exist(cl.chain, frame)) {
            text += indent + "skip (outputs exist, --skip-existing)\n";
            continue;
        }
        for (const Step& s : cl.chain) {
            std::error_code ec;
            if (s.name == "input" || s.name == "--render") {
                const std::string path = s.path.at(frame);
                text += indent + (s.name == "input" ? "read   " : "render ") + path
                        + (fs::exists(path, ec) ? "" : "   (missing)") + "\n";
            } else if (s.name == "-o") {
                const std::string path = s.path.at(frame);
                if (s.text_value == "split") {
                    text += indent + "write  " + path + "   (one file per manifest name)\n";
                    continue;
                }
                std::string note;
                if (fs::exists(path, ec))
                    note = o.no_clobber ? "   (exists: kept, --no-clobber)"
                                        : "   (exists: overwritten)";
                text += indent + "write  " + path + note + "\n";
            }
        }
    }
    std::fputs(text.c_str(), stdout);
}

const Step* first_sequence_step(const CommandLine& cl)
{
    for (const Step& s : cl.chain)
        if ((s.name == "input" || s.name == "--render" || s.name == "--graph")
            && s.path.has_frame())
            return &s;
    return nullptr;
}

std::vector<int> frame_list(const CommandLine& cl, bool& batch)
{
    const Options& o = cl.options;
    const Step* first_sequence = first_sequence_step(cl);
    batch = first_sequence || !o.frames_text.empty();
    if (!o.frames_text.empty() && !first_sequence)
        throw Error(ErrorKind::Usage, "--frames", "no input has a frame token (####, %04d or @@@@)");
    for (const Step& s : cl.chain)
        if (s.name == "-o" && s.path.has_frame() != batch)
            throw Error(ErrorKind::Usage, "-o " + s.arg, batch ? "every frame would write this one file: add "
                                                    "a frame token (####, %04d or @@@@)"
                                                  : "has a frame token but no input is a sequence");
    if (!batch)
        return { 0 };
    std::vector<int> frames;
    if (!o.frames_text.empty()) {
        frames = o.frames;
    } else {
        if (first_sequence->name == "--render")
            throw Error(ErrorKind::Usage, "--render " + first_sequence->arg, "a scene sequence needs --frames");
        frames = sequence_frames(first_sequence->path);
    }
    if (o.chunk)
        frames = chunk_slice(frames, o.chunk->first, o.chunk->second);
    return frames;
}

// The frames that run: those whose input is on disk (`missing`: the others, in order); with
// `strict` only those before the first missing one, whose index goes to `first_missing`.
std::vector<int> frames_to_run(const std::vector<int>& frames, const std::vector<int>& missing,
                               bool strict, size_t& first_missing)
{
    std::vector<int> to_run;
    for (size_t i = 0, m = 0; i < frames.size(); ++i) {
        if (m < missing.size() && frames[i] == missing[m]) {
            ++m;
            if (strict) {
                first_missing = i;
                break;
            }
            continue;
        }
        to_run.push_back(frames[i]);
    }
    return to_run;
}

// Runs one frame of the chain (`i`-th of the run) and reports it; false when it failed.
bool run_one_frame(const CommandLine& cl, const Options& o, Reporter& reporter, int frame,
                   size_t i, bool batch)
{
    FrameRecord rec;
    FrameState st;
    st.options = &o;
    st.chain = &cl.chain;
    st.frame = frame;
    st.batch = batch;
    if (o.skip_existing && batch && outputs_exist(cl.chain, st.frame)) {
        rec.outcome = Outcome::Skipped;
        reporter.finish(i, std::move(rec), st);
        return true;
    }
    // No exception may leave a pool task: each is caught here and becomes the outcome.
    // Every error line names the file: an error without a context of its own (an
    // allocation failure) gets this frame's input as its context.
    const auto fail = [&](const Error& e) {
        rec.outcome = Outcome::Failed;
        rec.error = e.kind();
        const std::string message = e.context().empty() && !st.input.empty()
                                        ? Error(e.kind(), st.input, e.what()).what()
                                        : e.what();
        // A layer's warning that became the error (a refused sidecar) is said once.
        st.warnings.erase(std::remove(st.warnings.begin(), st.warnings.end(), message),
                          st.warnings.end());
        reporter.error(message);
    };
    try {
        for (const Step& step : cl.chain)
            run_step(st, step);
        rec.outcome = Outcome::Ok;
    } catch (const Error& e) {
        fail(e);
    } catch (const std::bad_alloc&) {
        fail(Error(ErrorKind::Resource, st.input, "out of memory"));
    } catch (const std::exception& e) {
        fail(Error(ErrorKind::Input, st.input, e.what()));
    }
    const bool ok = rec.outcome == Outcome::Ok;
    rec.status = st.status;
    rec.out = std::move(st.out);
    reporter.finish(i, std::move(rec), st);
    return ok;
}

// The summary line of a batch (or -v's timing) and the exit code of the whole run.
int summarise(const Options& o, const Reporter& reporter, size_t frames, size_t missing_reported,
              size_t not_started, bool batch)
{
    size_t ok = 0, skipped = 0, failed = missing_reported, not_run = not_started;
    int status = missing_reported ? exit_code(ErrorKind::Input, batch) : 0;
    for (const FrameRecord& r : reporter.records()) {
        ok += r.outcome == Outcome::Ok;
        skipped += r.outcome == Outcome::Skipped;
        failed += r.outcome == Outcome::Failed;
        if (r.outcome == Outcome::Failed)
            status = std::max(status, exit_code(r.error, batch));
        status = std::max(status, r.status);
    }
    const double t = reporter.elapsed();
    if (batch && o.verbosity > 0) {
        std::string line = OIIO::Strutil::fmt::format("idmatte: {} frames: {} done, {} failed",
                                                      frames, ok, failed);
        if (skipped)
            line += OIIO::Strutil::fmt::format(", {} skipped (outputs exist)", skipped);
        if (not_run)
            line += OIIO::Strutil::fmt::format(", {} not run (--strict)", not_run);
        line += OIIO::Strutil::fmt::format(", {:.2f} s, {:.2f} frames/s", t,
                                           t > 0 ? double(ok) / t : 0.0);
        std::fprintf(stderr, "%s\n", line.c_str());
    } else if (o.verbosity > 1) {
        std::fprintf(stderr, failed ? "idmatte: failed after %.3f s\n" : "idmatte: done in %.3f s\n", t);
    }
    return status;
}

}  // namespace

namespace {

// Frames in parallel, one per thread, each frame on its thread alone (its kernels, and
// OpenEXR's reads and writes, single-threaded). Every thread of the pool is busy with a frame,
// so a frame's inner loops handed to the pool would only queue behind another frame's work.
// Each thread takes the next frame when it is done, so uneven frames balance.
void run_frames_in_parallel(const CommandLine& cl, Reporter& reporter,
                            const std::vector<int>& to_run, bool batch)
{
    OIIO::attribute("exr_threads", -1);
    Options one_thread = cl.options;
    one_thread.threads = 1;
    const int pool = cl.options.threads > 0 ? cl.options.threads
                                            : OIIO::get_int_attribute("threads");
    const int threads = int(std::min<size_t>(size_t(std::max(1, pool)), to_run.size()));
    std::atomic<size_t> next{ 0 };
    OIIO::parallel_for(
        int64_t(0), int64_t(threads),
        [&](int64_t) {
            for (size_t i = next++; i < to_run.size(); i = next++)
                run_one_frame(cl, one_thread, reporter, to_run[i], i, batch);
        },
        OIIO::paropt(threads, OIIO::paropt::SplitDir::Y, 1));
}

}  // namespace

int exit_code(ErrorKind kind, bool batch)
{
    if (kind == ErrorKind::Output || batch)
        return 1;
    return 2;
}

int run_batch(const CommandLine& cl)
{
    const Options& o = cl.options;
    bool batch = false;
    const std::vector<int> frames = frame_list(cl, batch);
    if (o.threads > 0) {
        OIIO::attribute("threads", o.threads);
        OIIO::attribute("exr_threads", o.threads);
    }
    if (o.dry_run) {
        print_dry_run(cl, frames, batch);
        return 0;
    }
    if (frames.empty()) {
        if (o.verbosity > 0)
            std::fprintf(stderr, "idmatte: chunk %d/%d holds no frames: nothing to do\n",
                         o.chunk->first, o.chunk->second);
        return 0;
    }

    // Frames whose first sequence input is not on disk never run: one line reports them all.
    // With --strict, the first of them is the first failure: the frames before it run, none
    // after it.
    const Step* sequence = batch ? first_sequence_step(cl) : nullptr;
    const std::vector<int> missing = sequence ? missing_frames(sequence->path, frames)
                                              : std::vector<int>();
    size_t first_missing = frames.size();  // --strict: where the frame list is cut
    const std::vector<int> to_run = frames_to_run(frames, missing, o.strict, first_missing);
    if (!to_run.empty())
        check_graph_outputs(cl, to_run.front());  // from the layout: nothing computed yet

    Reporter reporter(o, to_run.size(), batch);
    size_t missing_reported = 0;  // frames reported missing, counted as failed
    if (!missing.empty() && !o.strict) {
        missing_reported = missing.size();
        reporter.error(Error(ErrorKind::Input, sequence->arg,
                             missing_frames_text(sequence->path, missing, frames.size()))
                           .what());
    }
    const auto run_frame = [&](size_t i) { return run_one_frame(cl, o, reporter, to_run[i], i, batch); };
    size_t not_started = 0;  // --strict: frames after the first failure
    if (o.strict) {
        // In order and one at a time (each with the whole pool for its kernels): a frame starts
        // only when every frame before it is written, so none starts after a failure.
        size_t i = 0;
        while (i < to_run.size() && run_frame(i))
            ++i;
        // to_run is frames[0, first_missing): the same indices.
        if (i < to_run.size()) {
            not_started = frames.size() - i - 1;
        } else if (first_missing < frames.size()) {
            missing_reported = 1;
            reporter.error(Error(ErrorKind::Input, sequence->arg,
                                 missing_frames_text(sequence->path, { frames[first_missing] },
                                                     frames.size()))
                               .what());
            not_started = frames.size() - first_missing - 1;
        }
    } else if (to_run.size() == 1) {
        run_frame(0);  // one frame: the kernels get the whole pool
    } else {
        run_frames_in_parallel(cl, reporter, to_run, batch);
    }
    reporter.end();

    return summarise(o, reporter, frames.size(), missing_reported, not_started, batch);
}

}  // namespace idmatte::cli
