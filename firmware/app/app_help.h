/*
 * app_help.h - the purpose of every terminal command, for `?` (help).
 *
 * `?` prints, after BEGIN, one line per command "<letter>=<name>: <purpose>"
 * (app_cmd.c walks its command table and asks here for the purpose), then END.
 */
#ifndef APP_HELP_H
#define APP_HELP_H

/* The purpose of command c (no comma, no '='), or "" when c is no command. */
const char *app_help_purpose(char c);

#endif /* APP_HELP_H */
