"""``python -m whole_body_control.planning.worker_main FD``: the planner's worker process
(:mod:`whole_body_control.planning.worker`), serving on the socket ``FD`` it inherited."""

import sys
from multiprocessing.connection import Connection

from whole_body_control.planning.worker import serve

if __name__ == "__main__":
    serve(Connection(int(sys.argv[1])))
