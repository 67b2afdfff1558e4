/* libeuroc_loopback_bind.so: bind() to "any address" becomes bind() to loopback.
 *
 * The rule: when the environment variable EUROC_LOOPBACK_ONLY is "1" (read at every
 * call), a bind() to the IPv4 wildcard address 0.0.0.0 (INADDR_ANY) binds 127.0.0.1
 * instead, and one to the IPv6 wildcard :: (in6addr_any) binds ::1; the port is kept.
 * Every other bind() (a given address, another family, the variable unset or not "1")
 * goes to the C library's bind() unchanged.
 *
 * Why: xmlrpcpp, roscpp's XML-RPC server, binds INADDR_ANY unconditionally (ROS_IP and
 * ROS_HOSTNAME only choose the address it advertises), so every roscpp node (rosout,
 * euroc_vision) would listen on all interfaces. env.sh puts this library in LD_PRELOAD
 * and sets EUROC_LOOPBACK_ONLY=1 when ROS_IP (or ROS_HOSTNAME) is a loopback address.
 *
 * Limits: it covers dynamically linked programs that call bind(); a socket that is never
 * bound explicitly (a UDP socket that sends first) is not affected. An IPv6 server bound
 * to ::1 no longer accepts IPv4-mapped connections as a dual-stack :: would.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

typedef int (*bind_fn)(int, const struct sockaddr *, socklen_t);

static int loopback_only(void) {
  const char *v = getenv("EUROC_LOOPBACK_ONLY");
  return v != NULL && strcmp(v, "1") == 0;
}

/* glibc declares bind() with a transparent union argument in C under _GNU_SOURCE;
 * SOCKADDR_ARG_PTR takes the plain pointer out of either form. */
#if defined(__USE_GNU) && !defined(__cplusplus)
#define SOCKADDR_ARG __CONST_SOCKADDR_ARG
#define SOCKADDR_ARG_PTR(a) ((a).__sockaddr__)
#else
#define SOCKADDR_ARG const struct sockaddr *
#define SOCKADDR_ARG_PTR(a) (a)
#endif

int bind(int fd, SOCKADDR_ARG arg, socklen_t len) {
  const struct sockaddr *addr = SOCKADDR_ARG_PTR(arg);
  bind_fn real = (bind_fn)dlsym(RTLD_NEXT, "bind");
  if (real == NULL) {
    errno = ENOSYS;
    return -1;
  }
  if (addr != NULL && loopback_only()) {
    if (addr->sa_family == AF_INET && len >= (socklen_t)sizeof(struct sockaddr_in)) {
      struct sockaddr_in in4;
      memcpy(&in4, addr, sizeof in4);
      if (in4.sin_addr.s_addr == htonl(INADDR_ANY)) {
        in4.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        return real(fd, (const struct sockaddr *)&in4, sizeof in4);
      }
    } else if (addr->sa_family == AF_INET6 && len >= (socklen_t)sizeof(struct sockaddr_in6)) {
      struct sockaddr_in6 in6;
      memcpy(&in6, addr, sizeof in6);
      if (IN6_IS_ADDR_UNSPECIFIED(&in6.sin6_addr)) {
        in6.sin6_addr = in6addr_loopback;
        return real(fd, (const struct sockaddr *)&in6, sizeof in6);
      }
    }
  }
  return real(fd, addr, len);
}
