// Empty translation unit: the precompiled-header donor targets of
// cmake/SeamposBuildSpeed.cmake need one source to build their header against.
