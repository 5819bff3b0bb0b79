/* SPDX-License-Identifier: MIT */
/* test_srv_sha256.c: SHA-256 against the FIPS 180-4 / NIST CSRC example vectors ("abc", the
 * empty message, the 448-bit two-block message, one million 'a'), incremental updates split at
 * every offset, and the fd helper. Any single wrong bit changes the digest, so equality with
 * the published values is the whole test. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sha256.h"
#include "srv_util.h"
#include "unit.h"

static void hex_of(const char *msg, size_t len, char out[65])
{
    srv_sha256_hex_of(msg, len, out);
}

TEST(fips_vectors)
{
    char h[65];
    hex_of("abc", 3, h);
    EXPECT(strcmp(h, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad") == 0);
    hex_of("", 0, h);
    EXPECT(strcmp(h, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855") == 0);
    const char *m2 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    hex_of(m2, strlen(m2), h);
    EXPECT(strcmp(h, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1") == 0);
    const char *m3 = "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopq"
                     "klmnopqrlmnopqrsmnopqrstnopqrstu";
    hex_of(m3, strlen(m3), h);
    EXPECT(strcmp(h, "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1") == 0);
}

TEST(million_a)
{
    struct srv_sha256 c;
    char chunk[1000];
    memset(chunk, 'a', sizeof chunk);
    srv_sha256_init(&c);
    for (int i = 0; i < 1000; i++)
        srv_sha256_update(&c, chunk, sizeof chunk);
    unsigned char d[32];
    char h[65];
    srv_sha256_final(&c, d);
    srv_sha256_hex(d, h);
    EXPECT(strcmp(h, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0") == 0);
}

TEST(split_updates)
{
    /* Lengths around the 55/56/64-byte padding boundaries, split at every offset. */
    char msg[200];
    for (size_t i = 0; i < sizeof msg; i++)
        msg[i] = (char)(i * 7 + 3);
    size_t lens[] = {55, 56, 63, 64, 65, 119, 120, 128, 200};
    for (size_t k = 0; k < sizeof lens / sizeof lens[0]; k++) {
        char whole[65];
        hex_of(msg, lens[k], whole);
        for (size_t cut = 0; cut <= lens[k]; cut++) {
            struct srv_sha256 c;
            unsigned char d[32];
            char h[65];
            srv_sha256_init(&c);
            srv_sha256_update(&c, msg, cut);
            srv_sha256_update(&c, msg + cut, lens[k] - cut);
            srv_sha256_final(&c, d);
            srv_sha256_hex(d, h);
            EXPECT(strcmp(h, whole) == 0);
        }
    }
}

TEST(fd_digest)
{
    char path[] = "/tmp/velum-sha-XXXXXX";
    int fd = mkstemp(path);
    EXPECT(fd >= 0);
    if (fd < 0)
        return;
    EXPECT(write(fd, "abc", 3) == 3);
    char h[65];
    EXPECT(srv_sha256_fd(fd, 3, h) == 0);
    EXPECT(strcmp(h, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad") == 0);
    EXPECT(srv_sha256_fd(fd, 4, h) == -1); /* the file is shorter than asked */
    close(fd);
    unlink(path);
}

TEST(ct_equal)
{
    EXPECT(srv_ct_equal("secret-token-123", 16, "secret-token-123", 16) == 1);
    EXPECT(srv_ct_equal("secret-token-123", 16, "secret-token-124", 16) == 0);
    EXPECT(srv_ct_equal("secret-token-123", 16, "secret-token-12", 15) == 0);
    EXPECT(srv_ct_equal("", 0, "", 0) == 1);
}

int main(void)
{
    RUN(fips_vectors);
    RUN(million_a);
    RUN(split_updates);
    RUN(fd_digest);
    RUN(ct_equal);
    UNIT_END();
}
