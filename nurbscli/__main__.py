from nurbscli.cli import main

main()
