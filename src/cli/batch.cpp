// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Running the chain over frames: the frame list, parallel frames on OIIO's pool, ordered
// stdout, progress on a terminal, the summary and the exit code.
#include "cli.h"

#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/timer.h>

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
        if (!fs::exists(s.path.at(frame)))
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

std::vector<int> frame_list(const CommandLine& cl, bool& batch)
{
    const Options& o = cl.options;
    const Step* first_sequence = nullptr;
    for (const Step& s : cl.chain)
        if ((s.name == "input" || s.name == "--render" || s.name == "--graph")
            && s.path.has_frame()) {
            first_sequence = &s;
            break;
        }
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
        frames = first_sequence->path.frames_on_disk();
        if (frames.empty())
            throw Error(ErrorKind::Usage, first_sequence->arg, "no files match this sequence (give --frames)");
    }
    if (o.chunk)
        frames = chunk_slice(frames, o.chunk->first, o.chunk->second);
    return frames;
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

    Reporter reporter(o, frames.size(), batch);
    std::atomic<bool> stop { false };
    auto run_frame = [&](size_t i) {
        FrameRecord rec;
        FrameState st;
        st.options = &o;
        st.frame = frames[i];
        st.batch = batch;
        if (stop.load()) {
            reporter.finish(i, std::move(rec), st);
            return;
        }
        if (o.skip_existing && batch && outputs_exist(cl.chain, st.frame)) {
            rec.outcome = Outcome::Skipped;
            reporter.finish(i, std::move(rec), st);
            return;
        }
        // No exception may leave a pool task: each is caught here and becomes the outcome.
        // Every error line names the file: an error without a context of its own (an
        // allocation failure) gets this frame's input as its context.
        const auto fail = [&](const Error& e) {
            rec.outcome = Outcome::Failed;
            rec.error = e.kind();
            reporter.error(e.context().empty() && !st.input.empty()
                               ? Error(e.kind(), st.input, e.what()).what()
                               : e.what());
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
        if (rec.outcome != Outcome::Ok && o.strict)
            stop = true;
        rec.status = st.status;
        rec.out = std::move(st.out);
        reporter.finish(i, std::move(rec), st);
    };
    if (frames.size() == 1) {
        run_frame(0);  // one frame: the kernels get the whole pool
    } else {
        OIIO::parallel_for_chunked(
            0, int64_t(frames.size()), 1,
            [&](int64_t b, int64_t e) {
                for (int64_t i = b; i < e; ++i)
                    run_frame(size_t(i));
            },
            OIIO::paropt(o.threads, OIIO::paropt::SplitDir::Y, 1));
    }
    reporter.end();

    size_t ok = 0, skipped = 0, failed = 0, not_run = 0;
    int status = 0;
    for (const FrameRecord& r : reporter.records()) {
        ok += r.outcome == Outcome::Ok;
        skipped += r.outcome == Outcome::Skipped;
        not_run += r.outcome == Outcome::NotRun;
        failed += r.outcome == Outcome::Failed;
        if (r.outcome == Outcome::Failed)
            status = std::max(status, exit_code(r.error, batch));
        status = std::max(status, r.status);
    }
    const double t = reporter.elapsed();
    if (batch && o.verbosity > 0) {
        std::string line = OIIO::Strutil::fmt::format("idmatte: {} frames: {} done, {} failed",
                                                      frames.size(), ok, failed);
        if (skipped)
            line += OIIO::Strutil::fmt::format(", {} skipped (outputs exist)", skipped);
        if (not_run)
            line += OIIO::Strutil::fmt::format(", {} not run (--strict)", not_run);
        line += OIIO::Strutil::fmt::format(", {:.2f} s, {:.2f} frames/s", t,
                                           t > 0 ? double(ok) / t : 0.0);
        std::fprintf(stderr, "%s\n", line.c_str());
    } else if (o.verbosity > 1) {
        std::fprintf(stderr, "idmatte: done in %.3f s\n", t);
    }
    if (not_run)
        status = std::max(status, 1);
    return status;
}

}  // namespace idmatte::cli
