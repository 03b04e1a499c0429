/*
 * For the Wine tests only: Wine 8 has no bcryptprimitives.dll, whose ProcessPrng Rust's std
 * imports on Windows (every Windows 10 and later has it). Placed beside a test executable, this
 * DLL answers the call with RtlGenRandom (advapi32's SystemFunction036). It never ships in the
 * .fmu.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
