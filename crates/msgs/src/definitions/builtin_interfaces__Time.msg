# Time point: seconds and nanoseconds since the epoch (or since the clock's origin).
int32 sec
uint32 nanosec
