#!/bin/sh
# Renders deploy/nginx/probebake.conf.in into a complete nginx.conf on stdout: replaces the
# placeholders of its directive lines (comment lines are copied unchanged).
# Usage: render.sh [--listen ADDR] [--prefix DIR] [--user NAME] [--server-params PARAMS]
#                  [--template FILE] UPSTREAM...
#   UPSTREAM        a daemon: HOST:PORT or unix:PATH (at least one)
#   --listen ADDR   where nginx listens (@LISTEN@): HOST:PORT, PORT or unix:PATH; default 0.0.0.0:8980
#   --prefix DIR    absolute folder of the pid file, logs and temporary files (@PREFIX@); default
#                   /var/lib/probebake-lb. Created with its temp folders if missing.
#   --error-log T   error_log target (@ERROR_LOG@): a file or stderr; default DIR/error.log
#   --access-log F  access_log file (@ACCESS_LOG@), e.g. /dev/stdout; default DIR/access.log
#   --user NAME     emit `user NAME;` (@USER@; only used when nginx starts as root); default none,
#                   which is nginx's own default (nobody) under root
#   --server-params the parameters of every upstream `server` line; default
#                   "max_fails=1 fail_timeout=10s"
#   --template FILE default: probebake.conf.in beside this script
# Then: nginx -t -p DIR -e DIR/error.log -c FILE, and nginx -p DIR -e DIR/error.log -c FILE.
# POSIX sh and awk only (the Kubernetes balancer runs it in the nginx image).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
template="$here/probebake.conf.in"
listen="0.0.0.0:8980"
prefix="/var/lib/probebake-lb"
user=""
error_log=""
access_log=""
params="max_fails=1 fail_timeout=10s"
servers=""
usage() {
  echo "usage: render.sh [--listen ADDR] [--prefix DIR] [--error-log T] [--access-log F] [--user NAME]" \
    "[--server-params P] [--template FILE] UPSTREAM..." >&2
  exit 2
}
while [ $# -gt 0 ]; do
  case "$1" in
    --listen) [ $# -ge 2 ] || usage; listen="$2"; shift 2 ;;
    --prefix) [ $# -ge 2 ] || usage; prefix="$2"; shift 2 ;;
    --user) [ $# -ge 2 ] || usage; user="$2"; shift 2 ;;
    --error-log) [ $# -ge 2 ] || usage; error_log="$2"; shift 2 ;;
    --access-log) [ $# -ge 2 ] || usage; access_log="$2"; shift 2 ;;
    --server-params) [ $# -ge 2 ] || usage; params="$2"; shift 2 ;;
    --template) [ $# -ge 2 ] || usage; template="$2"; shift 2 ;;
    --) shift; break ;;
    -*) usage ;;
    *) servers="$servers $1"; shift ;;
  esac
done
for s in "$@"; do servers="$servers $s"; done
[ -n "$servers" ] || { echo "render.sh: at least one upstream daemon (HOST:PORT or unix:PATH)" >&2; exit 2; }
case "$prefix" in /*) ;; *) echo "render.sh: --prefix must be absolute: $prefix" >&2; exit 2 ;; esac
prefix=${prefix%/}
[ -n "$error_log" ] || error_log="$prefix/error.log"
[ -n "$access_log" ] || access_log="$prefix/access.log"
for s in $servers; do
  case "$s" in
    unix:/*) ;;
    unix:*) echo "render.sh: $s: a unix socket path must be absolute" >&2; exit 2 ;;
    *:[0-9]*) ;;
    *) echo "render.sh: $s is not HOST:PORT or unix:PATH" >&2; exit 2 ;;
  esac
done
for d in "$prefix" "$prefix/client_body" "$prefix/proxy" "$prefix/fastcgi" "$prefix/uwsgi" "$prefix/scgi"; do
  mkdir -p "$d" 2>/dev/null || true
done
user_line="# user: nginx's default"
[ -z "$user" ] || user_line="user $user;"
awk -v prefix="$prefix" -v listen="$listen" -v user_line="$user_line" -v servers="$servers" \
    -v params="$params" -v error_log="$error_log" -v access_log="$access_log" '
  function subst(line, key, value,   i) {
    while ((i = index(line, key)) > 0) line = substr(line, 1, i - 1) value substr(line, i + length(key))
    return line
  }
  /^[ \t]*#/ { print; next }  # comment lines are kept as they are
  /@UPSTREAM_SERVERS@/ {
    indent = $0; sub(/[^ \t].*$/, "", indent)
    n = split(servers, list, " ")
    for (k = 1; k <= n; k++) printf "%sserver %s %s;\n", indent, list[k], params
    next
  }
  /@USER@/ { print subst($0, "@USER@", user_line); next }
  {
    line = subst($0, "@ERROR_LOG@", error_log); line = subst(line, "@ACCESS_LOG@", access_log)
    line = subst(line, "@PREFIX@", prefix); print subst(line, "@LISTEN@", listen)
  }
' "$template"
