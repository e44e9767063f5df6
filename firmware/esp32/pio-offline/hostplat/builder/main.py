# Minimal PlatformIO platform for the host: PlatformIO's own program builder
# with the system gcc/g++, plus an `exec` target that runs the result.
from SCons.Script import Default, DefaultEnvironment

env = DefaultEnvironment()
program = env.BuildProgram()
env.AddPlatformTarget("exec", program, env.VerboseAction("$SOURCE", "Running $SOURCE"), "Execute")
Default([program])
