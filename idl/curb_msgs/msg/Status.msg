# The outcome of a request. Codes use gRPC's numbering (curb::StatusCode).

int32 OK=0
int32 CANCELLED=1
int32 UNKNOWN=2
int32 INVALID_ARGUMENT=3
int32 DEADLINE_EXCEEDED=4
int32 NOT_FOUND=5
int32 ALREADY_EXISTS=6
int32 PERMISSION_DENIED=7
int32 RESOURCE_EXHAUSTED=8
int32 FAILED_PRECONDITION=9
int32 ABORTED=10
int32 OUT_OF_RANGE=11
int32 UNIMPLEMENTED=12
int32 INTERNAL=13
int32 UNAVAILABLE=14
int32 DATA_LOSS=15

# One of the constants above.
int32 code

# "request processed" when OK; otherwise what failed and where (e.g. the offending field).
string message
