// What g++ on Linux needs to compile the report's wanderAndAvoid.cpp unchanged against the
// real ARIA: the seed declares `boolean obstacleLeft`, a Windows typedef that ARIA's headers
// do not provide on Linux. Passed with `-include`, so the seed's files are not edited.
#ifndef MJXBOT_LINUX_PRELUDE_H
#define MJXBOT_LINUX_PRELUDE_H
typedef bool boolean;
#endif
