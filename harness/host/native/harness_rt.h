// shader-harness: what the headless layer (headless.cpp) offers the recorder (recorder_hooks.cpp).
// The event stream is the contract's out/events.jsonl: one JSON object a line, written with
// write(2) as each event happens, so a crash keeps everything up to it.
#ifndef HARNESS_RT_H
#define HARNESS_RT_H
#include <string>
#include <cstddef>

namespace harness_rt
{
	int frame();                                   // the run loop's frame (0 before the first)
	int depth_bits();                              // of the pbuffer's configuration
	const std::string& out_dir();
	void emit(const std::string& json_object);     // one line of events.jsonl
	void note(const std::string& text);            // a "note" event: a leniency the run applied
	std::string quote(const char* s, size_t n);    // a JSON string literal
	std::string quote(const std::string& s);
	std::string num(double v);                     // a JSON number (%.9g; NaN/Infinity as Python reads them)
	bool write_file(const std::string& path, const void* data, size_t n);
}

// Defined by the recorder when it is linked in (weak: the build without it leaves them null).
extern "C" void harness_rec_own_begin() __attribute__((weak));   // before the harness's own GL queries
extern "C" void harness_rec_own_end() __attribute__((weak));     // after them: their errors dropped
#endif
