# nothing taught yet

