"""The isolation layer of ``wblab grade``: a student's controller runs in a child process that the
grader drives one loop period at a time (``SandboxSession``), and a student's plain functions
(Lab 1's ``rotate`` and ``key_points``, Labs 2-3's ``f``) run in one that answers a whole batch of
calls per round trip (``FunctionSession``); nothing but numbers and short messages crosses.

Layout: the parent (trusted) side is ``session`` and ``functions`` (the APIs), ``sandboxed`` (what
both share: spawning, budgets, verdicts, ending), ``channel`` (framed pipes, deadlines, capped
output), ``isolation`` (command lines, probes), ``private_copy``, ``uids``, ``limits`` and
``verdict``; the child side is ``runner`` with ``child_confine``, ``child_adapters`` and
``child_functions``; ``protocol`` is shared. The child side imports only the standard library, its
own folder and, for functions, numpy (imported before any student code, like MathScript's compiler).

What each isolation mode guarantees (when the grader runs as root; see the notes for non-root)
------------------------------------------------------------------------------------------------
Both modes: student code runs in another process, in its own session and process group, with
rlimits on CPU, address space, file size, open files and processes set before it runs; under a
uid of its own (drawn per session from a large pool, held by a lock, never shared, unable to
regain root; every capability set emptied, inheritable and ambient too, and checked by the runner
in /proc/self/status before the submission is read); never as uid 0: a root grader that cannot
lease a uid runs nobody (``preflight.check_uid_lease`` before the first student, and the session
itself refuses with verdict ``infrastructure``); with no_new_privs (set-uid programs give nothing)
and a seccomp filter that refuses namespaces, mounts, ptrace, BPF, perf, io_uring, keyrings, module loading and
file handles, and kills on a foreign syscall ABI (``child_seccomp``; x86-64 and aarch64); with an
environment built from nothing (no grader variable reaches it); with its stdout/stderr on capped
capture pipes and the grader's channel on other descriptors, whose every frame the parent checks
(magic, kind, sequence number, length, status, float count); as one process (the seccomp filter
refuses fork, vfork and clone without CLONE_THREAD; threads are allowed); under budgets of CPU
seconds it consumed, counted by the kernel in a cgroup of its own where the machine offers one
(``cgroups``, ``accounting``: equal CPU weight for every submission, memory and tasks bounded in
total), an idle budget from the scheduler's statistics, and a wall-clock backstop whose firing is
the machine's fault, not the student's; and with every process of its uid and its group killed when
the session ends.

bubblewrap: in addition, new mount, pid, net, ipc, uts (and cgroup) namespaces. The filesystem is
an empty tmpfs with, read-only, only /usr (and the /bin, /lib links), /etc/ld.so.cache and
/etc/localtime, the interpreter's prefix and site-packages, the runner's folder, the private copy
of this submission and, for MathScript, the installed ``wblab`` package folder; /dev is a minimal
read-only one; /tmp is a private tmpfs bounded by ``Limits.tmp_bytes``. Rubrics, other students'
submissions, results, the repository and the grader's home are not in the sandbox at all. No
network (a private loopback only). Other processes on the machine are invisible. The sandbox dies
with the grader (``--die-with-parent``).

process (the fallback): as root and where ``unshare`` allows it, no network and a pid namespace
with its own /proc (``isolation.unshare_net_prefix``: ``unshare -n -p -f -m --mount-proc`` under
``setpriv --pdeathsig KILL``), so no other process of the machine is visible or can be signalled;
else, when ``unshare -n`` works, only the network is cut. The student's
uid can read and write whatever any unprivileged user can: world-readable files anywhere (so keep
rubrics/ and submissions/ 0700 or 0600, owned by root: then they are unreadable; results and
reports are written 0600 in 0700 folders by ``reports.atomic``), world-
writable folders such as /tmp and /dev/shm (bounded only per file while it runs; what it left at
their top level is deleted when the session ends), SysV IPC objects (not cleaned up), the list of
processes and their command lines (only without the pid namespace), and Unix sockets that are open to all. Its own copy and work
folder are private to its uid. When the interpreter lives under a folder other users cannot enter
(e.g. pyenv in a 0700 /root), the runner keeps it importable through a descriptor opened before the
uid drop (``child_confine.reroute_unreachable_imports``). If the grader dies, the runner is killed
with it (PR_SET_PDEATHSIG), but processes the student started and moved to another session are
not (under bubblewrap the whole pid namespace dies).

Not done in either mode: without a writable cgroup (not root, or a container hiding them), CPU is
counted from /proc and shared per thread by the scheduler, and memory is bounded by RLIMIT_AS of the
one process (the sandbox's processes have oom_score_adj 1000, so the kernel's OOM killer takes
them first); the seccomp filter is a deny list (the rest of the kernel's system
calls stay reachable); no limit on disk use in process mode beyond RLIMIT_FSIZE per file.

When the grader is not root, there is no uid to drop to: bubblewrap then runs the student in a user
namespace (further ones disabled) as the grader's own uid, and process mode runs it as the grader's
uid, which can read and change everything the grader can and signal the grader itself: that is no
sandbox, so ``wblab grade`` refuses it for more than one submission, and the reports of one such
run say ``isolation: none (your own code only)`` (``preflight``). Use bubblewrap, or run the grader
as root.

Whatever the mode, nothing secret is on a command line the grader starts (the runner's setup JSON
holds descriptor numbers, the kind, the uid, the seed and the limits); in process mode without the
pid namespace the grader's own command line is visible to the student, as to any local user.
"""

from wblab.grade.sandbox.functions import CallResult, FunctionSession
from wblab.grade.sandbox.isolation import bubblewrap_available
from wblab.grade.sandbox.limits import Limits
from wblab.grade.sandbox.session import OBS_FIELDS, SandboxSession
from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict

__all__ = ["OBS_FIELDS", "CallResult", "FunctionSession", "Limits", "SandboxSession", "SubmissionFailed",
           "Verdict", "bubblewrap_available"]
