// SHA-1 of a buffer's bytes: the recording's buffers/<sha1>.bin are content-addressed.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

inline std::string harness_sha1(const unsigned char* data, size_t len)
{
	uint32_t h[5] = {0x67452301u, 0xEFCDAB89u, 0x98BADCFEu, 0x10325476u, 0xC3D2E1F0u};
	auto rol = [](uint32_t x, int n) { return (x << n) | (x >> (32 - n)); };
	auto block = [&](const unsigned char* p) {
		uint32_t w[80];
		for (int i = 0; i < 16; ++i)
			w[i] = (uint32_t(p[4 * i]) << 24) | (uint32_t(p[4 * i + 1]) << 16) | (uint32_t(p[4 * i + 2]) << 8) | uint32_t(p[4 * i + 3]);
		for (int i = 16; i < 80; ++i)
			w[i] = rol(w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16], 1);
		uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4];
		for (int i = 0; i < 80; ++i)
		{
			uint32_t f, k;
			if (i < 20) { f = (b & c) | (~b & d); k = 0x5A827999u; }
			else if (i < 40) { f = b ^ c ^ d; k = 0x6ED9EBA1u; }
			else if (i < 60) { f = (b & c) | (b & d) | (c & d); k = 0x8F1BBCDCu; }
			else { f = b ^ c ^ d; k = 0xCA62C1D6u; }
			uint32_t t = rol(a, 5) + f + e + k + w[i];
			e = d; d = c; c = rol(b, 30); b = a; a = t;
		}
		h[0] += a; h[1] += b; h[2] += c; h[3] += d; h[4] += e;
	};
	size_t full = len / 64;
	for (size_t i = 0; i < full; ++i)
		block(data + 64 * i);
	unsigned char tail[128] = {0};
	size_t rest = len - 64 * full;
	memcpy(tail, data + 64 * full, rest);
	tail[rest] = 0x80;
	size_t tl = rest + 9 <= 64 ? 64 : 128;
	uint64_t bits = uint64_t(len) * 8;
	for (int i = 0; i < 8; ++i)
		tail[tl - 1 - i] = static_cast<unsigned char>(bits >> (8 * i));
	block(tail);
	if (tl == 128)
		block(tail + 64);
	char out[41];
	for (int i = 0; i < 5; ++i)
		snprintf(out + 8 * i, 9, "%08x", h[i]);
	return std::string(out, 40);
}
