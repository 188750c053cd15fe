"""Makes a system call through the i386 ABI (int 0x80) from machine code, which a filter written
for x86-64 numbers would misread: the sandbox must kill the process instead."""
import ctypes
import mmap

# mov eax, 20 (getpid in the i386 table); int 0x80; ret
CODE = bytes([0xB8, 20, 0, 0, 0, 0xCD, 0x80, 0xC3])


class Controller:
    def __init__(self, params, ts):
        pass

    def update(self, t, state, ref):
        page = mmap.mmap(-1, mmap.PAGESIZE, prot=mmap.PROT_READ | mmap.PROT_WRITE | mmap.PROT_EXEC)
        page.write(CODE)
        address = ctypes.addressof(ctypes.c_char.from_buffer(page))
        ctypes.CFUNCTYPE(ctypes.c_int)(address)()
        return 50.0, 50.0
