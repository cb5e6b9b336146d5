/* TEST ONLY, never inside an FMU. Wine 8.0 has no bcryptprimitives.dll, whose ProcessPrng
 * Rust's std (1.78 and later) imports on Windows for its hash-map seeds; real Windows 10 and
 * later ship it. This stand-in, put into the test's Wine prefix, answers ProcessPrng with
 * BCryptGenRandom (which Wine has) so the win64 binaries load under Wine.
 *
 *   x86_64-w64-mingw32-gcc -shared -O2 -o bcryptprimitives.dll bcryptprimitives_stand_in.c -lbcrypt
 */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!BCRYPT_SUCCESS(BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG))) {
            return FALSE;
        }
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
